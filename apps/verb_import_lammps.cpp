// forceline import-lammps: a static state made in LAMMPS (a dump of the atoms and a dump local
// of the contacts) written as a forceline state file, optionally into an ensemble folder that
// `forceline analyse` reads.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <regex>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "interop/lammps_import.hpp"

namespace forceline::apps {

namespace {
const char* kHelp =
    R"(usage: forceline import-lammps ATOMS CONTACTS --out STATE.h5 [--lammps-input IN]
           [--frozen-types T [T ...] | --frozen-group G] [--experiment EXP.json]
           [--timestep N] [--static-threshold E] [--assume-static] [--realisation K]

Reads one frame of ATOMS (`dump custom`: id x y z radius, and type mass vx vy vz omegax
omegay omegaz fx fy fz where available, f_W[1] .. f_W[8] of `fix W wall/gran ... contacts`)
and the frame of the same timestep of CONTACTS (`dump local` of `compute property/local
patom1 patom2` and `compute pair/local dist fx fy fz p1 p2 p3 p4`), and writes STATE.h5 in the
schema of forceline's own static states (docs/FORMATS.md). Pairs that do not touch and pairs
of two frozen particles are dropped. Columns are found by name: patom1 ... p4 as they are, or
c_ID[k] / f_ID[k] through the compute and fix commands of IN.

  --lammps-input IN    the LAMMPS input script, or the log.lammps that echoes it: names the
                       c_ID[k] and f_ID[k] columns, gives the walls (fix wall/gran), the frozen
                       group (fix freeze, the default), gravity (fix gravity) and the time step
  --frozen-types T..   atoms of these types are frozen (bumpy walls); or --frozen-group G
  --experiment EXP     the geometry the analysis bins by (box, base, side walls, walls,
                       dimension, gravity, stop threshold). With --out DIR/realisation_NNNNN/
                       state.h5 it is copied to DIR/experiment.json (or checked against the copy
                       there), so that `forceline analyse DIR` reads the folder
  --timestep N         the frame to import (default: the last of ATOMS)
  --static-threshold E static when the kinetic energy per mobile grain is below E at the
                       snapshot (default: the experiment's stop threshold, else 1e-10)
  --assume-static      a dump without velocities counts as static
  --realisation K      the realisation index stored (default: from realisation_NNNNN)

docs/LAMMPS_IMPORT.md has the LAMMPS lines that write both dumps.
)";

int parse_type(const std::string& s) {
  const long long v = parse_integer("--frozen-types", s);
  if (v < 1) throw std::invalid_argument("--frozen-types: bad type '" + s + "'");
  return static_cast<int>(v);
}

bool is_integer(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789,") == std::string::npos;
}
}  // namespace

int verb_import_lammps(const Args& args) {
  std::string atoms, contacts, out, script_path, experiment_path;
  interop::LammpsImportOptions opt;
  std::optional<std::int64_t> realisation;
  ArgCursor c(args, "import-lammps");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (c.is("--out")) {
      out = c.value();
    } else if (c.is("--lammps-input")) {
      script_path = c.value();
    } else if (c.is("--experiment")) {
      experiment_path = c.value();
    } else if (c.is("--frozen-types")) {
      // "2 3" or "2,3"
      while (const std::string* v = c.take_if(is_integer)) {
        for (std::size_t p = 0; p <= v->size();) {
          const std::size_t q = std::min(v->find(',', p), v->size());
          opt.frozen_types.push_back(parse_type(v->substr(p, q - p)));
          p = q + 1;
        }
      }
      if (opt.frozen_types.empty()) throw std::invalid_argument("--frozen-types needs atom types");
    } else if (c.is("--frozen-group")) {
      opt.frozen_group = c.value();
    } else if (c.is("--timestep")) {
      opt.timestep = c.integer();
    } else if (c.is("--static-threshold")) {
      opt.static_threshold = c.number();
      if (!(*opt.static_threshold > 0))
        throw std::invalid_argument("--static-threshold must be > 0");
    } else if (c.is("--assume-static")) {
      opt.assume_static = true;
    } else if (c.is("--realisation")) {
      realisation = c.integer(0);
    } else if (c.positional() && atoms.empty()) {
      atoms = c.arg();
    } else if (c.positional()) {
      c.single(contacts, "CONTACTS file");
    } else {
      c.unknown();
    }
  }
  if (atoms.empty() || contacts.empty()) throw c.missing("ATOMS and CONTACTS");
  if (out.empty()) throw c.missing("--out STATE.h5");

  namespace fs = std::filesystem;
  // DIR/realisation_NNNNN/state.h5: an ensemble folder that `forceline analyse DIR` reads
  const fs::path out_path(out);
  const std::string parent = out_path.parent_path().filename().string();
  std::smatch m;
  const bool in_ensemble = std::regex_match(parent, m, std::regex("realisation_([0-9]+)"));
  opt.realisation = realisation ? *realisation : in_ensemble ? std::stoll(m[1].str()) : 0;

  std::optional<interop::LammpsScript> script;
  if (!script_path.empty()) script = interop::read_lammps_script(script_path);
  std::optional<ensemble::Experiment> e;
  if (!experiment_path.empty()) e = ensemble::read_experiment(experiment_path);
  opt.script = script ? &*script : nullptr;
  opt.experiment = e ? &*e : nullptr;

  std::string ensemble_dir;
  bool copy_held = false;  // DIR/experiment.json was there before (and is the same)
  if (in_ensemble) {
    const fs::path dir = out_path.parent_path().parent_path();
    ensemble_dir = (dir.empty() ? fs::path(".") : dir).string();
    if (e) {
      copy_held = fs::exists(fs::path(ensemble_dir) / "experiment.json");
      ensemble::adopt_experiment_copy(ensemble_dir, *e, experiment_path);
    }
  }

  interop::LammpsImportReport rep;
  const ensemble::ParticleState st = interop::import_lammps(atoms, contacts, opt, &rep);
  if (!out_path.parent_path().empty()) fs::create_directories(out_path.parent_path());
  ensemble::write_state(out, st);

  std::printf("imported timestep %lld: %zu atoms (%zu frozen), %zu contact entries\n",
              static_cast<long long>(rep.timestep), rep.atoms, rep.frozen, rep.rows);
  std::printf(
      "kept %zu touching pairs and %zu wall contacts; dropped %zu pairs not touching, "
      "%zu frozen-frozen pairs, %zu frozen-wall contacts\n",
      rep.pairs, rep.wall_contacts, rep.not_touching, rep.frozen_pairs, rep.frozen_wall_contacts);
  if (rep.has_forces)
    std::printf(
        "contacts + gravity vs dumped forces: largest difference %.2e of the mean normal "
        "force\n",
        rep.force_mismatch);
  for (const auto& n : rep.notes) std::printf("note: %s\n", n.c_str());
  std::printf("%s\n", st.message.c_str());
  std::printf("%s: %s state\n", out.c_str(), st.is_static ? "static" : "NOT static");
  if (in_ensemble && !e)
    std::printf("note: no --experiment: `forceline analyse %s` needs %s/experiment.json\n",
                ensemble_dir.c_str(), ensemble_dir.c_str());
  else if (in_ensemble)
    std::printf("ensemble folder %s (experiment.json %s)\n", ensemble_dir.c_str(),
                copy_held ? "already there, the same" : "written");
  return 0;
}

}  // namespace forceline::apps
