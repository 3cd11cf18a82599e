// quavctl/validation.hpp - fixed-capacity report of violated parameter constraints.
//
// Parameters are checked when they are set (set_params / validate()), never in
// the hot loop. A report lists every violated constraint by field name, the
// allowed range as text, and the offending value. No heap, no exceptions: the
// field name is copied into a small fixed buffer.
// Stack: a report is 10 issues of 56 bytes (576 B on x86-64, 568 B on Cortex-M: with the
// set_params call tree it stays within 1 KB on every target, docs/embedded.md), and a
// parameter tree is checked into ONE report: each params struct's validate_into(r, prefix)
// appends to the caller's report (validate() is its by-value form for the top level), and
// set_params_into(r, ...) applies through the same report, so set_params holds one report
// and a name buffer per level, never a report per sub-struct (scripts/check_stack.sh).
#pragma once

#include <cmath>
#include <cstddef>
#include "quavctl/math.hpp"

namespace quavctl {

/// One violated constraint: which field, the range it must lie in, and its value.
struct ParamIssue {
  static constexpr std::size_t kNameLen = 40;  ///< size of the field-name buffer, terminator included (longer names are cut)
  char field[kNameLen] = {0};   ///< dotted field path, e.g. "arsmc.phi.alpha"
  const char* range = "";       ///< allowed range, e.g. "(1, 2)"
  double value = 0.0;           ///< offending value (NaN shown as nan)
};

/// Fixed-capacity report of the violated parameter constraints (no heap, no exceptions):
/// what every validate() and set_params() returns.
class ValidationReport {
 public:
  static constexpr std::size_t kCapacity = 10;  ///< stored issues; more are counted (dropped())

  /// True when no constraint was violated (none stored and none dropped).
  bool ok() const noexcept { return count_ == 0 && dropped_ == 0; }
  /// The number of stored issues (at most kCapacity).
  std::size_t size() const noexcept { return count_; }
  /// Issues beyond kCapacity are counted but not stored.
  std::size_t dropped() const noexcept { return dropped_; }
  /// Stored issue i, for i < size().
  const ParamIssue& operator[](std::size_t i) const noexcept { return issues_[i]; }

  /// Record a violated constraint. `prefix` and `name` are joined with '.'.
  void add(const char* prefix, const char* name, const char* range, double value) noexcept {
    add_indexed(prefix, name, -1, range, value);
  }

  /// Record an issue for element i of a vector field: "<prefix>.<name>[i]".
  void add_elem(const char* prefix, const char* name, int i, const char* range, double value) noexcept {
    add_indexed(prefix, name, i < 0 ? 0 : i, range, value);
  }

  /// Record an issue for a field of element i of an array of structs:
  /// "<prefix>.<name>[i].<field>" (e.g. "mixer.layout.rotors[2].k_f").
  void add_item(const char* prefix, const char* name, int i, const char* field, const char* range, double value) noexcept {
    add_indexed(prefix, name, i < 0 ? 0 : i, range, value, field);
  }

  /// "<prefix>.<name>" and, for i >= 0, "[i]" (then ".<suffix>" when given), written
  /// straight into the stored issue (no name buffer on the stack); the index always fits
  /// (the name is cut before it), the suffix is cut at the end of the buffer.
  void add_indexed(const char* prefix, const char* name, int i, const char* range, double value,
                   const char* suffix = nullptr) noexcept {
    if (count_ >= kCapacity) {
      ++dropped_;
      return;
    }
    ParamIssue& is = issues_[count_++];
    const std::size_t end = ParamIssue::kNameLen - 1 - (i >= 0 ? 6 : 0);  // room for "[999]"
    std::size_t n = 0;
    auto put = [&](const char* s) {
      for (; s && *s && n < end; ++s) is.field[n++] = *s;
    };
    if (prefix && *prefix) {
      put(prefix);
      put(".");
    }
    put(name);
    if (i >= 0) {
      is.field[n++] = '[';
      if (i >= 100) is.field[n++] = char('0' + (i / 100) % 10);
      if (i >= 10) is.field[n++] = char('0' + (i / 10) % 10);
      is.field[n++] = char('0' + i % 10);
      is.field[n++] = ']';
    }
    if (suffix && *suffix && n + 1 < ParamIssue::kNameLen - 1) {
      is.field[n++] = '.';
      for (const char* c = suffix; *c && n < ParamIssue::kNameLen - 1; ++c) is.field[n++] = *c;
    }
    is.field[n] = '\0';
    is.range = range;
    is.value = value;
  }

  /// Append another report's issues, their names prefixed with `prefix` (if any).
  void merge(const ValidationReport& o, const char* prefix = "") noexcept {
    for (std::size_t i = 0; i < o.count_; ++i) add(prefix, o.issues_[i].field, o.issues_[i].range, o.issues_[i].value);
    dropped_ += o.dropped_;
  }

  /// "<a>.<b>" into buf (just b when a is empty), truncated to the buffer; returns buf.
  static const char* join(char (&buf)[ParamIssue::kNameLen], const char* a, const char* b) noexcept {
    std::size_t n = 0;
    for (; a && *a && n + 1 < sizeof(buf); ++a) buf[n++] = *a;
    if (n > 0 && n + 1 < sizeof(buf)) buf[n++] = '.';
    for (; b && *b && n + 1 < sizeof(buf); ++b) buf[n++] = *b;
    buf[n] = '\0';
    return buf;
  }

  // ---- checks: each records an issue and returns false when violated ----
  /// Record an issue unless v is finite and > 0; true when it holds.
  template <class T>
  bool positive(const char* prefix, const char* name, T v) noexcept {
    if (is_finite(v) && v > T(0)) return true;
    add(prefix, name, "(0, inf)", double(v));
    return false;
  }
  /// Record an issue unless v is finite and >= 0; true when it holds.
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
  /// Element-wise nonnegative(); names are "<name>[i]".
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
  /// Record an issue for each element that is not finite; names are "<name>[i]".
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
  /// Record an issue unless v is finite; true when it is.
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
