#pragma once
// The figures stage: DIR/figures/*.png drawn by scripts/plot_pipeline.py (Debian's
// python3-matplotlib and python3-h5py), redrawn only when what it reads changed.
#include <string>
#include <vector>

#include "pipeline/fingerprints.hpp"

namespace forceline::pipeline {

struct FiguresInputs {
  std::string out;          // DIR as given (the script's argument)
  std::string plot_script;  // .../plot_pipeline.py
  std::string analysis, analysis_total;
  std::string analyse_fingerprint, closure_fingerprint;
};

struct FiguresResult {
  bool failed = false;               // the script failed (exit code 4; everything else done)
  std::vector<std::string> figures;  // DIR/figures/*.png by name, sorted
};

// The interpreter: FORCELINE_PYTHON, else /usr/bin/python3, else python3 on PATH.
std::string python();
std::string shell_quote(const std::string& s);  // '...' for /bin/sh

FiguresResult figures_stage(const FiguresInputs& in, Stamps& stamps);

}  // namespace forceline::pipeline
