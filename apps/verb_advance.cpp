// forceline advance: advance a state (a LAMMPS dump, or a lattice) by N steps under a JSON
// contact model, write the final dump and print the timings per phase.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "core/lattice.hpp"
#include "core/shear_history.hpp"
#include "core/simulation.hpp"
#include "ensemble/model_config.hpp"
#include "interop/lammps_dump.hpp"
#include "interop/lammps_import.hpp"
#include "io/json_reader.hpp"

namespace forceline::apps {

namespace {

const char* kHelp = R"(usage: forceline advance CONFIG.json [--steps N] [--in DUMP] [--out DUMP]
                         [--threads T] [--frozen-types T1,T2,...]
                         [--contacts CONTACTS [--lammps-input IN]]

Advances a state by N steps and writes the final LAMMPS dump (17 significant digits).
CONFIG.json holds the model (contact, dt, skin, gravity, box, walls, threads; see
docs/CONFIG.md), "steps", "initial" ({"dump": FILE, "frozen_types": [..], "contacts": FILE,
"lammps_input": FILE} or {"lattice": {"n": [nx,ny,nz], "spacing": s, "origin": [..],
"diameter": [dmin,dmax], "jitter": j, "speed": v, "seed": k}}) and "output" ({"dump": FILE}).
With CONTACTS (the `dump local` of the same timestep, as forceline import-lammps reads it),
the shear history of every contact is rebuilt from its tangential force, so friction carries
on; without it the history starts at zero (said at run time). Command-line options override
the file.
)";

struct Options {
  std::string config;
  std::int64_t steps = -1;
  std::string in, out;
  int threads = 0;
  std::vector<int> frozen_types;
  bool frozen_given = false;
  std::string contacts, lammps_input;
};

Options parse(const Args& args) {
  Options o;
  ArgCursor c(args, "advance");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      std::exit(0);
    } else if (c.is("--steps")) {
      o.steps = c.integer(0, std::numeric_limits<std::int64_t>::max());
    } else if (c.is("--in")) {
      o.in = c.value();
    } else if (c.is("--out")) {
      o.out = c.value();
    } else if (c.is("--contacts")) {
      o.contacts = c.value();
    } else if (c.is("--lammps-input")) {
      o.lammps_input = c.value();
    } else if (c.is("--threads")) {
      o.threads = static_cast<int>(c.integer(1));
    } else if (c.is("--frozen-types")) {
      o.frozen_given = true;
      const std::string v = c.value();
      for (std::size_t p = 0; p < v.size();) {
        const std::size_t q = v.find(',', p);
        o.frozen_types.push_back(static_cast<int>(parse_integer(c.arg(), v.substr(p, q - p))));
        p = q == std::string::npos ? v.size() : q + 1;
      }
    } else if (c.positional()) {
      c.single(o.config, "CONFIG.json");
    } else {
      c.unknown();
    }
  }
  if (o.config.empty()) throw c.missing("CONFIG.json");
  return o;
}

}  // namespace

int verb_advance(const Args& args) {
  Options o = parse(args);
  const nlohmann::json j = io::load_json_file(o.config);
  io::JsonReader r(j, o.config);
  core::SimulationConfig cfg = ensemble::read_simulation_config(r);
  std::int64_t steps = r.integer("steps", 0);
  if (o.steps >= 0) steps = o.steps;
  if (steps < 0) r.fail("steps", "must be >= 0");
  if (o.threads > 0) cfg.threads = o.threads;

  core::Particles particles;
  std::string source;
  std::string contacts = o.contacts, lammps_input = o.lammps_input;
  std::optional<interop::LammpsScript> script;
  std::optional<ensemble::ParticleState> imported;  // with --contacts: the network
  if (!o.in.empty() || (r.has("initial") && r.json().at("initial").contains("dump"))) {
    std::string dump = o.in;
    std::vector<int> frozen = o.frozen_types;
    if (r.has("initial")) {
      io::JsonReader ini = r.object("initial");
      if (dump.empty())
        dump = ini.string("dump");
      else
        ini.string("dump", "");
      if (ini.has("frozen_types") && !o.frozen_given)
        for (double t : ini.numbers("frozen_types", 0)) frozen.push_back(static_cast<int>(t));
      else
        ini.mark_read("frozen_types");
      if (contacts.empty())
        contacts = ini.string("contacts", "");
      else
        ini.string("contacts", "");
      if (lammps_input.empty())
        lammps_input = ini.string("lammps_input", "");
      else
        ini.string("lammps_input", "");
      ini.mark_read("lattice");
      ini.finish();
    }
    if (!lammps_input.empty() && contacts.empty())
      throw std::invalid_argument("--lammps-input names the columns of --contacts: give both");
    if (!contacts.empty()) {
      // the state with its contact network: the tangential forces give the shear history
      if (!lammps_input.empty()) script = interop::read_lammps_script(lammps_input);
      interop::LammpsImportOptions io;
      io.frozen_types = frozen;
      io.script = script ? &*script : nullptr;
      io.assume_static = true;  // the last frame of the dump, and the contacts of its timestep
      imported = interop::import_lammps(dump, contacts, io);
      if (imported->walls.size() != cfg.walls.size())
        throw std::invalid_argument(
            contacts + ": the state has " + std::to_string(imported->walls.size()) +
            " analytic walls (fix wall/gran), " + o.config + " has " +
            std::to_string(cfg.walls.size()) + ": their shear histories cannot be matched");
      particles = imported->particles;
    } else {
      const auto frames = interop::read_dump(dump);
      if (frames.empty()) throw std::runtime_error(dump + ": dump file has no frame");
      particles = interop::particles_from_frame(frames.back(), dump, frozen);
    }
    source = dump;
  } else {
    io::JsonReader ini = r.object("initial");
    io::JsonReader l = ini.object("lattice");
    core::LatticeSpec s;
    const auto n = l.numbers("n", 3);
    for (std::size_t a = 0; a < 3; ++a) {
      if (n[a] < 1 || n[a] != std::floor(n[a])) l.fail("n", "expected three positive integers");
      s.n[a] = static_cast<int>(n[a]);
    }
    const auto d = l.numbers("diameter", 2, {0.8, 1.2});
    if (!(d[0] > 0) || d[1] < d[0])
      l.fail("diameter", "expected [dmin, dmax] with 0 < dmin <= dmax");
    s.d_min = d[0];
    s.d_max = d[1];
    s.spacing = l.positive("spacing", 1.25 * d[1]);
    if (s.spacing < d[1])
      l.fail("spacing",
             "lattice spacing is smaller than the largest diameter: grains would overlap");
    const auto org = l.numbers("origin", 3, {cfg.box.lo[0], cfg.box.lo[1], cfg.box.lo[2]});
    s.origin = {org[0], org[1], org[2]};
    s.jitter = l.non_negative("jitter", 0.0);
    s.speed = l.non_negative("speed", 0.0);
    s.seed = static_cast<std::uint64_t>(l.integer("seed", 1));
    l.finish();
    ini.finish();
    particles = core::make_lattice(s);
    source = "lattice";
  }
  std::string out = o.out;
  if (r.has("output")) {
    io::JsonReader w = r.object("output");
    if (out.empty())
      out = w.string("dump", "");
    else
      w.string("dump", "");
    w.finish();
  }
  r.finish();
  if (particles.size() == 0)
    throw std::runtime_error(o.config + ": the initial state has no particle");

  double min_mass = particles.mass[0];
  for (double m : particles.mass) min_mass = std::min(min_mass, m);
  ensemble::validate_time_step(cfg, min_mass, o.config);

  core::Simulation sim(cfg, std::move(particles));
  const auto t0 = std::chrono::steady_clock::now();
  sim.setup();
  if (imported) {
    const auto rs = core::restore_shear_history(sim, imported->particles, imported->contacts);
    if (rs.missing > 0)
      throw std::runtime_error(contacts + ": " + std::to_string(rs.missing) +
                               " contacts are not in the neighbour list of " + source +
                               " (dumps of different timesteps?)");
    std::printf(
        "shear history rebuilt from the tangential forces of %zu pair and %zu wall "
        "contacts (%s)\n",
        rs.pairs, rs.walls, contacts.c_str());
  } else if (source != "lattice") {
    std::printf(
        "shear history starts at zero (no --contacts): friction is reset, so grains "
        "may slip until the tangential springs have reloaded\n");
  }
  sim.timers().reset();
  const auto t1 = std::chrono::steady_clock::now();
  sim.run(steps);
  const auto t2 = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(t2 - t1).count();
  const double n = static_cast<double>(sim.particles().size());
  std::printf("forceline advance: %zu particles from %s, %lld steps, %d thread(s)\n",
              sim.particles().size(), source.c_str(), static_cast<long long>(steps), cfg.threads);
  std::printf(
      "setup %.3f s; loop %.3f s; %.1f ns per particle-step; %lld neighbour rebuilds; "
      "%.2f listed pairs per particle\n",
      std::chrono::duration<double>(t1 - t0).count(), wall,
      steps > 0 ? 1e9 * wall / (n * static_cast<double>(steps)) : 0.0,
      static_cast<long long>(sim.rebuild_count()),
      static_cast<double>(sim.neighbors().pairs()) / n);
  std::printf(
      "kinetic energy per mobile particle %.6g m_p g d_p\n",
      sim.kinetic_energy() / std::max<double>(1.0, static_cast<double>(sim.mobile_count())));
  std::fputs(sim.timers().table().c_str(), stdout);
  if (!out.empty()) {
    interop::write_dump_file(out, sim.particles(), sim.config().box, sim.step_count());
    std::printf("wrote %s\n", out.c_str());
  }
  return 0;
}

}  // namespace forceline::apps
