#pragma once
// How the pipeline writes numbers in its messages, JSON strings and summary.md, and the
// mean and standard error over realisations it reports.
#include <string>
#include <utility>
#include <vector>

namespace forceline::pipeline {

std::string num(double x);                    // %.17g: every bit (closure expressions)
std::string brief(double x);                  // %g: "4", "0.5", "12.5" (messages)
std::string fixed(double x, int digits = 3);  // %.*f; "-" when not finite
std::string sci(double x);                    // %.2e; "-" when not finite
// Mean and standard error over the finite values (NaN where there are too few).
std::pair<double, double> mean_se(const std::vector<double>& v);
std::string pm(std::pair<double, double> v, int digits = 3);  // "m ± se"

}  // namespace forceline::pipeline
