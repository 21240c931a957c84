#include "core/pair_kernel.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string_view>

namespace forceline::core {

bool avx512_kernel_available() {
#if defined(FORCELINE_AVX512_KERNEL)
  // the -m flags core/CMakeLists.txt gives pair_rows_avx512.cpp, feature by feature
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

PairKernel resolve_pair_kernel(PairKernel requested) {
  if (requested == PairKernel::automatic) {
    if (const char* env = std::getenv("FORCELINE_KERNEL"); env != nullptr) {
      const std::string_view e(env);
      if (e == "generic")
        requested = PairKernel::generic;
      else if (e == "avx512")
        requested = PairKernel::avx512;
      else if (e != "auto" && !e.empty())
        throw std::invalid_argument("FORCELINE_KERNEL=" + std::string(e) +
                                    ": expected generic, avx512 or auto");
    }
  }
  if (requested == PairKernel::automatic)
    return avx512_kernel_available() ? PairKernel::avx512 : PairKernel::generic;
  if (requested == PairKernel::avx512 && !avx512_kernel_available())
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

const char* pair_kernel_name(PairKernel k) {
  switch (k) {
    case PairKernel::automatic:
      return "automatic";
    case PairKernel::generic:
      return "generic";
    case PairKernel::avx512:
      return "avx512";
  }
  return "?";
}

}  // namespace forceline::core
