// quavctl/validation.hpp - fixed-capacity report of violated parameter constraints.
//
// Parameters are checked when they are set (set_params / validate()), never in
// the hot loop. A report lists every violated constraint by field name, the
// allowed range as text, and the offending value. No heap, no exceptions: the
// field name is copied into a small fixed buffer.
#pragma once

#include <cmath>
#include <cstddef>
#include "quavctl/math.hpp"

namespace quavctl {

struct ParamIssue {
  static constexpr std::size_t kNameLen = 48;
  char field[kNameLen] = {0};   ///< dotted field path, e.g. "arsmc.phi.alpha"
  const char* range = "";       ///< allowed range, e.g. "(1, 2)"
  double value = 0.0;           ///< offending value (NaN shown as nan)
};

class ValidationReport {
 public:
  static constexpr std::size_t kCapacity = 32;

  bool ok() const noexcept { return count_ == 0 && dropped_ == 0; }
  std::size_t size() const noexcept { return count_; }
  /// Issues beyond kCapacity are counted but not stored.
  std::size_t dropped() const noexcept { return dropped_; }
  const ParamIssue& operator[](std::size_t i) const noexcept { return issues_[i]; }

  /// Record a violated constraint. `prefix` and `name` are joined with '.'.
  void add(const char* prefix, const char* name, const char* range, double value) noexcept {
    if (count_ >= kCapacity) {
      ++dropped_;
      return;
    }
    ParamIssue& is = issues_[count_++];
    std::size_t n = 0;
    auto put = [&](const char* s) {
      for (; s && *s && n + 1 < ParamIssue::kNameLen; ++s) is.field[n++] = *s;
    };
    if (prefix && *prefix) {
      put(prefix);
      put(".");
    }
    put(name);
    is.field[n] = '\0';
    is.range = range;
    is.value = value;
  }

  /// Record an issue for element i of a vector field: "<prefix>.<name>[i]".
  void add_elem(const char* prefix, const char* name, int i, const char* range, double value) noexcept {
    char buf[ParamIssue::kNameLen];
    std::size_t n = 0;
    for (const char* c = name; *c && n + 8 < sizeof(buf); ++c) buf[n++] = *c;
    buf[n++] = '[';
    if (i < 0) i = 0;
    if (i >= 100) buf[n++] = char('0' + (i / 100) % 10);
    if (i >= 10) buf[n++] = char('0' + (i / 10) % 10);
    buf[n++] = char('0' + i % 10);
    buf[n++] = ']';
    buf[n] = '\0';
    add(prefix, buf, range, value);
  }

  /// Append another report's issues, their names prefixed with `prefix` (if any).
  void merge(const ValidationReport& o, const char* prefix = "") noexcept {
    for (std::size_t i = 0; i < o.count_; ++i) add(prefix, o.issues_[i].field, o.issues_[i].range, o.issues_[i].value);
    dropped_ += o.dropped_;
  }

  /// "<a>.<b>" into buf (just b when a is empty), truncated to the buffer.
  static void join(char (&buf)[ParamIssue::kNameLen], const char* a, const char* b) noexcept {
    std::size_t n = 0;
    for (; a && *a && n + 1 < sizeof(buf); ++a) buf[n++] = *a;
    if (n > 0 && n + 1 < sizeof(buf)) buf[n++] = '.';
    for (; b && *b && n + 1 < sizeof(buf); ++b) buf[n++] = *b;
    buf[n] = '\0';
  }

  // ---- checks: each records an issue and returns false when violated ----
  template <class T>
  bool positive(const char* prefix, const char* name, T v) noexcept {
    if (is_finite(v) && v > T(0)) return true;
    add(prefix, name, "(0, inf)", double(v));
    return false;
  }
  template <class T>
  bool nonnegative(const char* prefix, const char* name, T v) noexcept {
    if (is_finite(v) && v >= T(0)) return true;
    add(prefix, name, "[0, inf)", double(v));
    return false;
  }
  /// Open interval (lo, hi); `range` is its text, e.g. "(1, 2)".
  template <class T>
  bool open_interval(const char* prefix, const char* name, T v, T lo, T hi, const char* range) noexcept {
    if (is_finite(v) && v > lo && v < hi) return true;
    add(prefix, name, range, double(v));
    return false;
  }
  /// Element-wise checks on a fixed-size Eigen vector; names are "<name>[i]".
  template <class V>
  bool positive_each(const char* prefix, const char* name, const V& v) noexcept {
    bool ok = true;
    for (int i = 0; i < int(v.size()); ++i)
      if (!(is_finite(v[i]) && v[i] > 0)) {
        add_elem(prefix, name, i, "(0, inf)", double(v[i]));
        ok = false;
      }
    return ok;
  }
  template <class V>
  bool nonnegative_each(const char* prefix, const char* name, const V& v) noexcept {
    bool ok = true;
    for (int i = 0; i < int(v.size()); ++i)
      if (!(is_finite(v[i]) && v[i] >= 0)) {
        add_elem(prefix, name, i, "[0, inf)", double(v[i]));
        ok = false;
      }
    return ok;
  }
  template <class V>
  bool finite_each(const char* prefix, const char* name, const V& v) noexcept {
    bool ok = true;
    for (int i = 0; i < int(v.size()); ++i)
      if (!is_finite(v[i])) {
        add_elem(prefix, name, i, "finite", double(v[i]));
        ok = false;
      }
    return ok;
  }
  template <class T>
  bool finite_value(const char* prefix, const char* name, T v) noexcept {
    if (is_finite(v)) return true;
    add(prefix, name, "finite", double(v));
    return false;
  }

 private:
  ParamIssue issues_[kCapacity];
  std::size_t count_ = 0;
  std::size_t dropped_ = 0;
};

}  // namespace quavctl
