// SPDX-License-Identifier: BSD-3-Clause
/// @brief GPS / GST / BDT week-time conversions; see gnss_time.hpp.
#include "skyvis/nav/gnss_time.hpp"

#include <cmath>
#include <limits>

namespace skyvis::nav {

GpsTime add_seconds(const GpsTime& t, double dt_s) {
  GpsTime out;
  double sow = t.tow_s + dt_s;
  const double weeks = std::floor(sow / 604800.0);
  if (!(std::fabs(weeks) < 1e6)) {  // no GNSS time is 20 000 years away: NaN, not an int overflow
    out.week = t.week;
    out.tow_s = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  sow -= weeks * 604800.0;
  out.week = t.week + static_cast<std::int32_t>(weeks);
  out.tow_s = sow;
  return out;
}

WeekTime to_system_time(const GpsTime& t, std::uint8_t gnss_id) {
  WeekTime out{t.week, t.tow_s};
  if (gnss_id == 2) {
    out.week -= kGstWeekOffset;
  } else if (gnss_id == 3) {
    const GpsTime shifted = add_seconds(t, kBdtMinusGpst_s);
    out.week = shifted.week - kBdtWeekOffset;
    out.sow_s = shifted.tow_s;
  }
  return out;
}

}  // namespace skyvis::nav
