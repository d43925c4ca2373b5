#pragma once
/// \file
/// A compile-time list of types and a loop over it (a fold expression: no recursion, no
/// run-time dispatch). The scene builder, the statistics and `ararat info` iterate the primitive
/// types of the scene description with it (scene/scene_description.hpp, PrimitiveDescs).
#include <cstddef>
#include <type_traits>
#include <utility>

namespace ararat {

template <class... T>
struct TypeList {
    static constexpr std::size_t size = sizeof...(T);
};

namespace detail {
template <class T, class... U>
constexpr std::size_t type_index() {
    constexpr bool same[] = {std::is_same_v<T, U>..., false};
    for (std::size_t i = 0; i < sizeof...(U); ++i)
        if (same[i]) return i;
    return sizeof...(U);
}
template <class F, class... T>
constexpr void for_each_type_of(TypeList<T...>, F& f) {
    (f.template operator()<T>(), ...);
}
}  // namespace detail

/// Position of T in the list L (a compile error if it is not there).
template <class T, class L>
struct type_index;
template <class T, class... U>
struct type_index<T, TypeList<U...>> {
    static constexpr std::size_t value = detail::type_index<T, U...>();
    static_assert(value < sizeof...(U), "type not in the list");
};
template <class T, class L>
inline constexpr std::size_t type_index_v = type_index<T, L>::value;

/// f.template operator()<T>() for every T of L, in order: f is a lambda `[&]<class T>() {...}`.
template <class L, class F>
constexpr void for_each_type(F&& f) {
    detail::for_each_type_of(L{}, f);
}

}  // namespace ararat
