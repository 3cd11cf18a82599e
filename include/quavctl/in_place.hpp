// quavctl/in_place.hpp - reset a plain output struct to its default value in place.
//
// `out = Output{}` builds the default object as a stack temporary and copies it (GCC does
// so for the Eigen-holding outputs: a 336-byte CascadeOutput<float> in the step's frame).
// Destroying and default-constructing the object where it lives writes the same values
// without the temporary. For trivially destructible types only (every quavctl output).
#pragma once

#include <new>
#include <type_traits>

namespace quavctl {

template <class T>
inline void reset_in_place(T& obj) noexcept {
  static_assert(std::is_trivially_destructible<T>::value, "reset_in_place: trivially destructible types only");
  ::new (static_cast<void*>(&obj)) T();
}

}  // namespace quavctl
