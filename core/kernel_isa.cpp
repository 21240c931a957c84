#include "core/kernel_isa.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

namespace forceline::core {

bool avx512_kernels_available() {
#if defined(FORCELINE_AVX512_KERNEL)
  // the -m flags core/CMakeLists.txt gives kernels_avx512.cpp, feature by feature
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx2") &&
         __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") &&
         __builtin_cpu_supports("popcnt");
#else
  return false;
#endif
}

KernelIsa resolve_kernel_isa(KernelIsa requested) {
  if (requested == KernelIsa::automatic) {
    if (const char* env = std::getenv("FORCELINE_KERNEL"); env != nullptr) {
      const std::string_view e(env);
      if (e == "generic")
        requested = KernelIsa::generic;
      else if (e == "avx512")
        requested = KernelIsa::avx512;
      else if (e != "auto" && !e.empty())
        throw std::invalid_argument("FORCELINE_KERNEL=" + std::string(e) +
                                    ": expected generic, avx512 or auto");
    }
  }
  if (requested == KernelIsa::automatic)
    return avx512_kernels_available() ? KernelIsa::avx512 : KernelIsa::generic;
  if (requested == KernelIsa::avx512 && !avx512_kernels_available())
    throw std::invalid_argument(
#if defined(FORCELINE_AVX512_KERNEL)
        "the avx512 pair kernel needs a CPU with AVX-512 (F, BW, CD, DQ, VL); this one "
        "has not"
#else
        "this build has no avx512 pair kernel (not x86-64, built with FORCELINE_NATIVE, or with "
        "FORCELINE_AVX512_KERNEL=OFF)"
#endif
    );
  return requested;
}

const char* kernel_isa_name(KernelIsa k) {
  switch (k) {
    case KernelIsa::automatic:
      return "automatic";
    case KernelIsa::generic:
      return "generic";
    case KernelIsa::avx512:
      return "avx512";
  }
  return "?";
}

}  // namespace forceline::core
