#include "pipeline/figures_stage.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace forceline::pipeline {

namespace fs = std::filesystem;

std::string python() {
  if (const char* p = std::getenv("FORCELINE_PYTHON")) return p;
  return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

FiguresResult figures_stage(const FiguresInputs& in, Stamps& stamps) {
  const fs::path dir(in.out);
  const fs::path figdir = dir / "figures";
  FiguresResult r;
  const std::string fp =
      hex(fnv1a(in.analyse_fingerprint + in.closure_fingerprint +
                files_fingerprint({in.analysis, in.analysis_total}, dir) + text_of(in.plot_script) +
                text_of((dir / "free_surface.csv").string())));
  if (stamps.matches("figures", fp, {(figdir / "force_lines.png").string()})) {
    std::printf("pipeline: [figures] up to date\n");
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string cmd =
        shell_quote(python()) + " " + shell_quote(in.plot_script) + " " + shell_quote(in.out);
    std::printf("pipeline: [figures] %s\n", cmd.c_str());
    std::fflush(stdout);
    const int rc = std::system(cmd.c_str());
    if (rc != 0) {
      std::fprintf(stderr,
                   "pipeline: [figures] failed (exit %d): needs python3 with matplotlib, numpy and "
                   "h5py (Debian: python3-matplotlib python3-h5py); everything else is done\n",
                   rc);
      r.failed = true;
    } else {
      stamps.record("figures", fp, seconds_since(t0));
    }
  }
  if (fs::exists(figdir))
    for (const auto& entry : fs::directory_iterator(figdir))
      if (entry.path().extension() == ".png") r.figures.push_back(entry.path().filename().string());
  std::sort(r.figures.begin(), r.figures.end());
  return r;
}

}  // namespace forceline::pipeline
