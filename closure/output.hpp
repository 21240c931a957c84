#pragma once
// Writes a closure solution as HDF5 (io::h5) and CSV (docs/CLOSURE.md lists the datasets).
// Every file is written to a temporary name in the target folder and renamed only when all
// of them are complete, so a failure leaves no partial output.
#include <string>
#include <vector>

#include "closure/config.hpp"
#include "closure/solution.hpp"

namespace forceline::closure {

// provenance: free text stored with the output (program version, git revision, command).
// Returns the paths written.
std::vector<std::string> write_outputs(const Solution& solution, const ClosureConfig& config,
                                       const std::string& directory, const std::string& provenance);

}  // namespace forceline::closure
