#pragma once
// One command of a LAMMPS input as its words, and reading a number from it: what the script
// reader (lammps_script.hpp) and the contact line's reader (lammps_contact_line.hpp) share.
#include <cstddef>
#include <string>
#include <vector>

namespace forceline::interop {

struct LammpsCommand {
  std::vector<std::string> words;
  int line = 0;  // of the command's first line in its file
};

// Throws std::runtime_error "file:line: what".
// v to 17 significant digits (%.17g): LAMMPS, and forceline, read it back exactly.
std::string exact_number(double v);

[[noreturn]] void fail_at(const std::string& file, int line, const std::string& what);

// Word k of c as a finite number; throws naming the file, the line and `what` when it is
// missing or not a number.
double number_word(const std::string& file, const LammpsCommand& c, std::size_t k,
                   const char* what);

}  // namespace forceline::interop
