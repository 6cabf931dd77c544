/// \file config.hpp
/// \brief Compiler portability macros used across lithodem.
#ifndef LITHODEM_CORE_CONFIG_HPP
#define LITHODEM_CORE_CONFIG_HPP

// Zero-size members for policies and states that carry nothing (a scene without rolling
// resistance stores no rolling spring). MSVC spells the attribute differently.
#if defined(_MSC_VER) && !defined(__clang__)
#define LITHODEM_NO_UNIQUE_ADDRESS [[msvc::no_unique_address]]
#else
#define LITHODEM_NO_UNIQUE_ADDRESS [[no_unique_address]]
#endif

#if defined(__GNUC__) || defined(__clang__)
#define LITHODEM_ALWAYS_INLINE inline __attribute__((always_inline))
#define LITHODEM_UNLIKELY(x) __builtin_expect(!!(x), 0)
// Inlines every call made by the function (the hot loops: the contact law inlined into the
// contact loop keeps the pair geometry in registers and lets unused fields go).
#define LITHODEM_FLATTEN __attribute__((flatten))
#else
#define LITHODEM_ALWAYS_INLINE inline
#define LITHODEM_UNLIKELY(x) (x)
#define LITHODEM_FLATTEN
#endif

// OpenMP is optional: the force loop is parallel when the translation unit is compiled with
// OpenMP (CMake option LITHODEM_OPENMP links OpenMP::OpenMP_CXX); otherwise it is serial.
// Defining LITHODEM_HAS_OPENMP=0 before the first lithodem include keeps a translation unit
// serial even when it is compiled with OpenMP.
#if !defined(LITHODEM_HAS_OPENMP)
#if defined(_OPENMP)
#define LITHODEM_HAS_OPENMP 1
#else
#define LITHODEM_HAS_OPENMP 0
#endif
#endif
#if LITHODEM_HAS_OPENMP
#if !defined(_OPENMP)
#error "LITHODEM_HAS_OPENMP=1 needs a translation unit compiled with OpenMP (-fopenmp)"
#endif
#include <omp.h>
#endif

// The inline namespace of the parts whose function bodies differ with OpenMP (the scene, the
// threaded cell search). A program may mix translation units compiled with and without
// OpenMP: each then names its own types (lithodem::omp1::simulation<...> or
// lithodem::serial1::simulation<...>), so the linker cannot merge two different bodies under
// one name (an ODR violation that would otherwise go unnoticed). Users keep writing
// lithodem::simulation.
#if LITHODEM_HAS_OPENMP
#define LITHODEM_ABI_NAMESPACE omp1
#else
#define LITHODEM_ABI_NAMESPACE serial1
#endif

#endif
