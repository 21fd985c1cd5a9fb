// SPDX-License-Identifier: BSD-3-Clause
/// @brief Parser of the SVM model text format (classify/svm_model_file.hpp). No heap: tokens are
///        read in place and numbers converted by the parser's own decimal reader.
#include "skyvis/classify/svm_model_file.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace skyvis::classify {

namespace {

/// Decimal number "[+-]digits[.digits][e[+-]digits]" → float, without strtof: newlib's strtod
/// allocates (Balloc) and pulls in the reentrant stdio layer. Up to 19 significant digits are
/// kept (Python writes float32 values with at most 9); 10^e is applied with exact powers of ten
/// (≤ 1e22), so the double result is within a few ulps before rounding to float.
bool parse_decimal(const char* t, std::size_t len, float& out) {
  std::size_t i = 0;
  bool negative = false;
  if (i < len && (t[i] == '+' || t[i] == '-')) negative = t[i++] == '-';
  std::uint64_t mantissa = 0;
  int digits = 0, exponent = 0;
  bool any = false;
  for (; i < len && t[i] >= '0' && t[i] <= '9'; ++i, any = true) {
    if (digits < 19) {
      mantissa = mantissa * 10 + static_cast<std::uint64_t>(t[i] - '0');
      digits += mantissa != 0;
    } else {
      ++exponent;  // digits beyond 19 only scale
    }
  }
  if (i < len && t[i] == '.') {
    for (++i; i < len && t[i] >= '0' && t[i] <= '9'; ++i, any = true) {
      if (digits < 19) {
        mantissa = mantissa * 10 + static_cast<std::uint64_t>(t[i] - '0');
        digits += mantissa != 0;
        --exponent;
      }
    }
  }
  if (!any) return false;
  if (i < len && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    bool exp_negative = false;
    if (i < len && (t[i] == '+' || t[i] == '-')) exp_negative = t[i++] == '-';
    int e = 0;
    bool exp_any = false;
    for (; i < len && t[i] >= '0' && t[i] <= '9'; ++i, exp_any = true) {
      if (e < 10000) e = e * 10 + (t[i] - '0');
    }
    if (!exp_any) return false;
    exponent += exp_negative ? -e : e;
  }
  if (i != len) return false;
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                      1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  double v = static_cast<double>(mantissa);
  if (mantissa != 0) {
    if (exponent > 60 || exponent < -80) return false;  // far outside float's range
    for (int e = exponent; e > 0; e -= 22) v *= kPow10[e > 22 ? 22 : e];
    for (int e = -exponent; e > 0; e -= 22) v /= kPow10[e > 22 ? 22 : e];
  }
  if (negative) v = -v;
  if (!(std::fabs(v) <= 3.4028234663852886e38)) return false;
  out = static_cast<float>(v);
  return true;
}

/// Cursor over one line of the text.
struct Line {
  const char* p;
  const char* end;

  void skip_space() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
  }
  /// Next whitespace-separated token; false at the end of the line.
  bool token(const char*& t, std::size_t& len) {
    skip_space();
    if (p >= end) return false;
    t = p;
    while (p < end && *p != ' ' && *p != '\t' && *p != '\r') ++p;
    len = static_cast<std::size_t>(p - t);
    return true;
  }
  bool number(float& out) {
    const char* t = nullptr;
    std::size_t len = 0;
    if (!token(t, len)) return false;
    return parse_decimal(t, len, out);
  }
  bool at_end() {
    skip_space();
    return p >= end;
  }
};

bool equals(const char* t, std::size_t len, const char* word) {
  return std::strlen(word) == len && std::strncmp(t, word, len) == 0;
}

/// Reads exactly `count` numbers and the end of the line.
bool numbers(Line& line, float* out, int count) {
  for (int k = 0; k < count; ++k)
    if (!line.number(out[k])) return false;
  return line.at_end();
}

}  // namespace

Status parse_svm_model(const char* text, std::size_t n, SvmModelFile& out, SvmParseError& error) {
  out = SvmModelFile{};
  error = SvmParseError{};
  auto fail = [&](int line, const char* message) {
    error.line = line;
    error.message = message;
    return Status::InvalidArgument;
  };
  if (text == nullptr) return fail(0, "no model text");
  const char* p = text;
  const char* end = text + n;
  int line_no = 0;
  bool header = false, have_features = false, have_classes = false, have_gamma = false, have_bias = false;
  bool have_mean = false, have_std = false;
  int sv_expected = -1;  // set by the support_vectors line
  int d = 0;
  SvmModel& m = out.model;
  while (p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (eol == nullptr) eol = end;
    Line line{p, eol};
    p = eol < end ? eol + 1 : end;
    ++line_no;
    const char* key = nullptr;
    std::size_t klen = 0;
    if (!line.token(key, klen) || key[0] == '#') continue;
    if (!header) {
      float version = 0;
      if (!equals(key, klen, "skyvis-svm") || !line.number(version) || !line.at_end())
        return fail(line_no, "not a skyvis SVM model (expected 'skyvis-svm 1' first)");
      if (version != 1.0f) return fail(line_no, "unsupported model format version (this build reads 1)");
      header = true;
      continue;
    }
    if (sv_expected >= 0) {  // inside the support-vector block
      if (m.n_sv >= sv_expected) return fail(line_no, "more support-vector lines than 'support_vectors' says");
      line = Line{key, eol};
      float row[kMaxSvmFeatures + 1];
      if (!numbers(line, row, d + 1))
        return fail(line_no, "a support-vector line needs dual_coef and one number per feature");
      m.dual_coef[m.n_sv] = row[0];
      for (int k = 0; k < d; ++k) m.support_vectors[m.n_sv][k] = row[k + 1];
      ++m.n_sv;
      continue;
    }
    if (equals(key, klen, "features")) {
      // Once only: the scaling and the vectors are sized by it (a second one would leave
      // features without a scale).
      if (have_features) return fail(line_no, "'features' given twice");
      const char* t = nullptr;
      std::size_t len = 0;
      d = 0;
      while (line.token(t, len)) {
        if (d >= static_cast<int>(kMaxSvmFeatures)) {
          error.line = line_no;
          error.message = "more features than SKYVIS_MAX_SVM_FEATURES";
          return Status::CapacityExceeded;
        }
        if (len >= kMaxSvmNameLength) return fail(line_no, "feature name too long");
        std::memcpy(out.feature_names[d], t, len);
        out.feature_names[d][len] = '\0';
        ++d;
      }
      if (d == 0) return fail(line_no, "'features' names no feature");
      m.n_features = d;
      have_features = true;
    } else if (equals(key, klen, "classes")) {
      if (have_classes) return fail(line_no, "'classes' given twice");
      for (auto& name : out.class_names) {
        const char* t = nullptr;
        std::size_t len = 0;
        if (!line.token(t, len)) return fail(line_no, "'classes' needs two names");
        if (len >= kMaxSvmNameLength) return fail(line_no, "class name too long");
        std::memcpy(name, t, len);
        name[len] = '\0';
      }
      if (!line.at_end()) return fail(line_no, "'classes' needs exactly two names");
      have_classes = true;
    } else if (equals(key, klen, "C")) {
      if (!numbers(line, &out.C, 1) || !(out.C > 0)) return fail(line_no, "expected 'C <positive number>'");
    } else if (equals(key, klen, "gamma")) {
      if (!numbers(line, &m.gamma, 1) || !(m.gamma > 0)) return fail(line_no, "expected 'gamma <positive number>'");
      have_gamma = true;
    } else if (equals(key, klen, "bias")) {
      if (!numbers(line, &m.bias, 1)) return fail(line_no, "expected 'bias <number>'");
      have_bias = true;
    } else if (equals(key, klen, "scale_mean") || equals(key, klen, "scale_std")) {
      if (!have_features) return fail(line_no, "'features' must come before the scaling");
      const bool mean = key[6] == 'm';
      if (mean ? have_mean : have_std) return fail(line_no, "scaling given twice");
      float* v = mean ? m.scale_mean : m.scale_std;
      if (!numbers(line, v, d)) return fail(line_no, "expected one number per feature");
      if (!mean) {
        for (int k = 0; k < d; ++k)
          if (!(v[k] > 0)) return fail(line_no, "scale_std values must be positive");
      }
      (mean ? have_mean : have_std) = true;
    } else if (equals(key, klen, "support_vectors")) {
      float count = 0;
      if (!have_features) return fail(line_no, "'features' must come before the support vectors");
      if (!numbers(line, &count, 1) || count < 1 || count != std::floor(count))
        return fail(line_no, "expected 'support_vectors <count>'");
      if (count > static_cast<float>(kMaxSupportVectors)) {
        error.line = line_no;
        error.message = "more support vectors than SKYVIS_MAX_SUPPORT_VECTORS";
        return Status::CapacityExceeded;
      }
      sv_expected = static_cast<int>(count);
    } else {
      return fail(line_no, "unknown key");
    }
  }
  if (!header) return fail(line_no, "empty model file");
  if (!have_features || !have_classes || !have_gamma || !have_bias || !have_mean || !have_std)
    return fail(line_no, "incomplete model: needs features, classes, gamma, bias, scale_mean, scale_std");
  if (sv_expected < 0 || m.n_sv != sv_expected)
    return fail(line_no, "fewer support-vector lines than 'support_vectors' says");
  return Status::Ok;
}

}  // namespace skyvis::classify
