#include "interop/lammps_script.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace forceline::interop {

namespace {

// LAMMPS' reading: '&' at the end continues a line, '#' starts a comment outside quotes.
std::vector<LammpsCommand> commands(const std::string& text, std::vector<int>& skipped) {
  std::vector<LammpsCommand> out;
  std::istringstream in(text);
  std::string raw, joined;
  int lineno = 0, start = 0;
  while (std::getline(in, raw)) {
    ++lineno;
    if (joined.empty()) start = lineno;
    std::string s = raw;
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
    if (!s.empty() && s.back() == '&') {
      s.pop_back();
      joined += s + " ";
      continue;
    }
    joined += s;
    std::string cmd;
    char quote = 0;
    for (char c : joined) {
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#') {
        break;
      }
      cmd += c;
    }
    joined.clear();
    std::istringstream ws(cmd);
    LammpsCommand c;
    c.line = start;
    std::string w;
    while (ws >> w) c.words.push_back(w);
    if (c.words.empty()) continue;
    if (cmd.find('$') != std::string::npos) {
      skipped.push_back(start);
      continue;
    }
    out.push_back(std::move(c));
  }
  return out;
}

void read_wall_fix(LammpsScript& s, const LammpsCommand& c) {
  // fix ID group wall/gran model Kn Kt gamma_n gamma_t xmu dampflag wallstyle args keywords
  LammpsWallFix w;
  w.id = c.words[1];
  w.group = c.words[2];
  w.line = c.line;
  if (c.words.size() < 5) fail_at(s.file, c.line, "fix wall/gran: missing its model");
  const std::string m = c.words[4];
  if (!is_gran_model(m))
    fail_at(s.file, c.line,
            "fix " + w.id + " wall/gran " + m +
                ": only the hooke, hooke/history and hertz/history models can be imported");
  w.params = read_gran_params(s.file, c, 5, m);
  std::size_t k = 11;
  if (k < c.words.size() && c.words[k] == "limit_damping") ++k;
  if (k >= c.words.size()) fail_at(s.file, c.line, "fix wall/gran: missing the wall style");
  w.wallstyle = c.words[k];
  auto bound = [&](std::size_t q, const char* what) -> std::optional<double> {
    if (q < c.words.size() && c.words[q] == "NULL") return std::nullopt;
    return number_word(s.file, c, q, what);
  };
  if (w.wallstyle == "xplane" || w.wallstyle == "yplane" || w.wallstyle == "zplane") {
    w.lo = bound(k + 1, "the lower plane (lo)");
    w.hi = bound(k + 2, "the upper plane (hi)");
    k += 3;
  } else if (w.wallstyle == "zcylinder") {
    w.radius = number_word(s.file, c, k + 1, "the cylinder radius");
    k += 2;
  } else {
    fail_at(s.file, c.line,
            "fix " + w.id + " wall/gran " + w.wallstyle +
                ": only xplane, yplane, zplane and zcylinder walls can be imported");
  }
  for (; k < c.words.size(); ++k) {
    if (c.words[k] == "contacts") w.contacts = true;
    if (c.words[k] == "wiggle" || c.words[k] == "shear") w.moving = true;
  }
  s.walls.push_back(w);
}

void read_gravity(LammpsScript& s, const LammpsCommand& c) {
  // fix ID group gravity magnitude vector x y z (the only style along a fixed -z)
  const double g = number_word(s.file, c, 4, "the gravity magnitude");
  if (c.words.size() < 9 || c.words[5] != "vector")
    fail_at(s.file, c.line, "fix gravity: only the style 'vector 0 0 -1' is supported");
  const double vx = number_word(s.file, c, 6, "x"), vy = number_word(s.file, c, 7, "y"),
               vz = number_word(s.file, c, 8, "z");
  if (vx != 0 || vy != 0 || !(g * vz < 0))
    fail_at(s.file, c.line, "fix gravity: forceline needs gravity along -z (vector 0 0 -1)");
  if (s.gravity) fail_at(s.file, c.line, "a second fix gravity");
  s.gravity = std::fabs(g);
}

// A number, or an A:B / A:B:C sequence, of a group's type or id list.
bool in_list_entry(const std::string& e, std::int64_t v, bool& ok) {
  ok = true;
  std::vector<long long> p;
  std::stringstream ss(e);
  std::string part;
  while (std::getline(ss, part, ':')) {
    std::size_t used = 0;
    long long x = 0;
    try {
      x = std::stoll(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (part.empty() || used != part.size()) {
      ok = false;
      return false;
    }
    p.push_back(x);
  }
  if (p.size() == 1) return v == p[0];
  if (p.size() == 2 || p.size() == 3) {
    const long long stride = p.size() == 3 ? p[2] : 1;
    if (stride <= 0) {
      ok = false;
      return false;
    }
    return v >= p[0] && v <= p[1] && (v - p[0]) % stride == 0;
  }
  ok = false;
  return false;
}

}  // namespace

const LammpsCompute* LammpsScript::compute(const std::string& id) const {
  for (const auto& c : computes)
    if (c.id == id) return &c;
  return nullptr;
}

bool LammpsScript::in_group(const std::string& name, std::int64_t id, int type) const {
  if (name == "all") return true;
  bool defined = false;
  for (const auto& g : groups) {
    if (g.name != name) continue;
    defined = true;
    if (g.style != "type" && g.style != "id")
      fail_at(file, g.line,
              "group " + name + " " + g.style +
                  ": only groups given by type or id can select atoms here (use --frozen-types)");
    const std::int64_t v = g.style == "type" ? type : id;
    const auto& a = g.args;
    if (a.empty()) fail_at(file, g.line, "group " + name + ": no " + g.style + " given");
    const std::string& op = a[0];
    if (op == "<" || op == "<=" || op == ">" || op == ">=" || op == "==" || op == "!=" ||
        op == "<>") {
      const std::size_t need = op == "<>" ? 3 : 2;
      if (a.size() != need) fail_at(file, g.line, "group " + name + " " + op + ": wrong arguments");
      bool ok = true;
      std::vector<long long> x;
      for (std::size_t k = 1; k < a.size(); ++k) {
        try {
          x.push_back(std::stoll(a[k]));
        } catch (const std::exception&) {
          ok = false;
        }
      }
      if (!ok) fail_at(file, g.line, "group " + name + ": expected integers after " + op);
      const bool hit = op == "<"    ? v < x[0]
                       : op == "<=" ? v <= x[0]
                       : op == ">"  ? v > x[0]
                       : op == ">=" ? v >= x[0]
                       : op == "==" ? v == x[0]
                       : op == "!=" ? v != x[0]
                                    : (v >= x[0] && v <= x[1]);
      if (hit) return true;
      continue;
    }
    for (const auto& e : a) {
      bool ok = true;
      const bool hit = in_list_entry(e, v, ok);
      if (!ok) fail_at(file, g.line, "group " + name + ": cannot read '" + e + "'");
      if (hit) return true;
    }
  }
  if (!defined) throw std::runtime_error(file + ": group '" + name + "' is never defined");
  return false;
}

LammpsScript parse_lammps_script(const std::string& text, const std::string& file) {
  LammpsScript s;
  s.file = file;
  for (const LammpsCommand& c : commands(text, s.skipped_variable_lines)) {
    const auto& w = c.words;
    const std::string& cmd = w[0];
    if (cmd == "units" && w.size() >= 2) {
      s.units = w[1];
    } else if (cmd == "timestep" && w.size() >= 2) {
      s.timestep = number_word(file, c, 1, "the time step");
    } else if (cmd == "pair_style" && w.size() >= 2) {
      s.pair_style = w[1];
      s.pair.reset();
      if (w[1].rfind("gran/", 0) == 0) {
        const std::string m = w[1].substr(5);
        if (!is_gran_model(m)) fail_at(file, c.line, "unknown granular pair style " + w[1]);
        s.pair = read_gran_params(file, c, 2, m);
      }
    } else if (cmd == "group" && w.size() >= 3) {
      LammpsGroupCommand g{w[1], w[2], {w.begin() + 3, w.end()}, c.line};
      s.groups.push_back(g);
    } else if (cmd == "compute" && w.size() >= 4) {
      LammpsCompute k{w[1], w[2], w[3], {}, c.line};
      for (std::size_t q = 4; q < w.size(); ++q) {
        if (w[q] == "cutoff") break;  // options follow the keywords
        k.keywords.push_back(w[q]);
      }
      s.computes.erase(std::remove_if(s.computes.begin(), s.computes.end(),
                                      [&](const LammpsCompute& o) { return o.id == k.id; }),
                       s.computes.end());
      s.computes.push_back(k);
    } else if (cmd == "fix" && w.size() >= 4) {
      const std::string& style = w[3];
      if (style == "wall/gran") {
        s.walls.erase(std::remove_if(s.walls.begin(), s.walls.end(),
                                     [&](const LammpsWallFix& o) { return o.id == w[1]; }),
                      s.walls.end());
        read_wall_fix(s, c);
      } else if (style == "wall/gran/region") {
        s.region_walls.push_back(w[1]);
      } else if (style == "freeze") {
        s.freeze_group = w[2];
        s.freeze_line = c.line;
      } else if (style == "gravity") {
        read_gravity(s, c);
      }
    }
  }
  return s;
}

LammpsScript read_lammps_script(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the LAMMPS input");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_lammps_script(text, path);
}

}  // namespace forceline::interop
