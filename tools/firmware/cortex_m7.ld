/* SPDX-License-Identifier: BSD-3-Clause
 * Generic Cortex-M7 memory map (STM32H7-like: 2 MiB flash, 512 KiB SRAM) — large enough that
 * the link never fails on size; tools/footprint.py checks the real budget (budget.json).
 * STACK_BUDGET is reserved at the top of RAM and counted in the RAM figure. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K
  RAM   (rwx) : ORIGIN = 0x24000000, LENGTH = 512K
}
/* 15 KiB: the worst call chain measured by tools/footprint.py is 13.4 KiB (the skymask stage,
 * whose 11 KB spline scratch lives on the stack, not in .bss). */
STACK_BUDGET = 15K;
ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text*) KEEP(*(.init)) KEEP(*(.fini)) } > FLASH
  .rodata : { *(.rodata*) } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .init_array : {
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array))
    PROVIDE_HIDDEN(__init_array_end = .);
  } > FLASH
  _sidata = LOADADDR(.data);
  .data : { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
  .stack (NOLOAD) : { . = ALIGN(8); . = . + STACK_BUDGET; _estack = .; } > RAM
}
