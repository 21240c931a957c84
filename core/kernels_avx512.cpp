// The pair force loop (core/pair_rows.hpp) and the integrator's loops (core/integrate.hpp)
// built for AVX-512 without FMA (core/CMakeLists.txt sets the flags on this file alone).
// Everything they call is inlined (flatten, and always_inline on the shared helpers), so
// this object defines no symbol outside forceline::core::avx512 and kernel_avx512: no
// AVX-512 copy of a shared inline function can replace the generic one at link time
// (checked by the test kernel_isa_isolation, tests/CMakeLists.txt).
#if defined(FORCELINE_AVX512_KERNEL)
#define FORCELINE_KERNEL_NS kernel_avx512
#include "core/integrate.hpp"
#include "core/pair_rows.hpp"

namespace forceline::core::avx512 {

template <ContactLaw Law, bool Guard>
[[gnu::flatten]] void pair_rows(const PairRowsView& v, std::size_t begin, std::size_t end,
                                PairBlock& b, std::size_t split, double* far, bool update_history,
                                double& max_ov) {
  kernel_avx512::pair_rows<Law, false, Guard>(v, begin, end, b, split, far, update_history, max_ov);
}

template void pair_rows<ContactLaw::hooke, false>(const PairRowsView&, std::size_t, std::size_t,
                                                  PairBlock&, std::size_t, double*, bool, double&);
template void pair_rows<ContactLaw::hooke, true>(const PairRowsView&, std::size_t, std::size_t,
                                                 PairBlock&, std::size_t, double*, bool, double&);
template void pair_rows<ContactLaw::hertz, false>(const PairRowsView&, std::size_t, std::size_t,
                                                  PairBlock&, std::size_t, double*, bool, double&);
template void pair_rows<ContactLaw::hertz, true>(const PairRowsView&, std::size_t, std::size_t,
                                                 PairBlock&, std::size_t, double*, bool, double&);

IntegratorLoops integrator_loops() {
  return kernel_avx512::integrator_loops();
}

}  // namespace forceline::core::avx512
#endif
