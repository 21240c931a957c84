// HDF5 states and checkpoints: a checkpoint taken mid-deposition continues bitwise; damaged,
// truncated, foreign and newer files are rejected naming the file and the problem; h5py
// reads a state with nothing but the schema of docs/FORMATS.md.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"
#include "io/hdf5_file.hpp"

using namespace forceline;
namespace fs = std::filesystem;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The middle byte of the first stored chunk of dataset `name`: payload, not metadata.
std::uint64_t payload_offset(const std::string& file, const std::string& group,
                             const std::string& name) {
  io::h5::File f = io::h5::File::open(file);
  const auto chunks = f.root().group(group).storage(name);
  REQUIRE(!chunks.empty());
  return chunks.front().first + chunks.front().second / 2;
}

struct Tiny {
  ensemble::Experiment e = ensemble::read_experiment(test::tiny_box(), "tiny_box.json");
};

using test::tiny_state;

}  // namespace

TEST_CASE(
    "a checkpoint written to HDF5 mid-deposition continues bitwise to the same static state") {
  Tiny t;
  const std::string dir = test::scratch("ckpt_roundtrip");
  const std::string path = dir + "/checkpoint.h5";
  // uninterrupted
  ensemble::RealisationRunner a(t.e, 2);
  a.run();
  // stopped at the 60th check point (still depositing: the third fill comes later), saved,
  // read back, continued
  ensemble::RealisationRunner b(t.e, 2);
  int checks = 0;
  b.run([&](const ensemble::RealisationRunner& r) {
    if (++checks < 60) return true;
    ensemble::Provenance p;
    p.experiment = t.e.source;
    p.seed = r.seed();
    p.realisation = 2;
    ensemble::write_checkpoint(path, ensemble::make_checkpoint(r, p, 1.5));
    return false;
  });
  REQUIRE(checks == 60);
  ensemble::Checkpoint c = ensemble::read_checkpoint(path);
  CHECK(c.dynamic.step > 0);
  CHECK(c.depositor.inserted < test::kTinyCount);  // resumed while depositing
  CHECK(c.wall_seconds == 1.5);
  CHECK(c.provenance.realisation == 2);
  CHECK(c.provenance.experiment == t.e.source);
  ensemble::RealisationRunner resumed = test::resume_from(t.e, 2, std::move(c));
  // the progress line right after the resume gives the grains' energy (they are falling),
  // not the zero of a check that has not happened yet, which read as a static state
  {
    const auto& s = resumed.simulation();
    const double ke = s.kinetic_energy() / static_cast<double>(s.mobile_count());
    REQUIRE(ke > 1e-3);
    char want[64];
    std::snprintf(want, sizeof want, "KE/N = %.2e ", ke);
    CHECK(resumed.status_line().find(want) != std::string::npos);
  }
  const auto res = resumed.run();
  CHECK(res.is_static);
  CHECK(a.simulation().step_count() == resumed.simulation().step_count());
  test::check_same_particles(a.simulation().particles(), resumed.simulation().particles());
}

TEST_CASE(
    "a checkpoint taken at the check point of a fill, before the rebuild, continues bitwise") {
  // at the check point where the second fill is inserted the neighbour list is still that
  // of the particles before it (the rebuild comes with the next step): the checkpoint holds
  // it as it is, and the resumed run carries its history through that rebuild
  Tiny t;
  const std::string path = test::scratch("ckpt_at_fill") + "/checkpoint.h5";
  ensemble::RealisationRunner a(t.e, 1);
  a.run();
  ensemble::RealisationRunner b(t.e, 1);
  std::int64_t first_fill = -1;
  bool written = false;
  b.run([&](const ensemble::RealisationRunner& r) {
    const auto inserted = static_cast<std::int64_t>(r.depositor().inserted());
    if (first_fill < 0) first_fill = inserted;
    if (inserted == first_fill) return true;
    ensemble::Provenance p;
    p.experiment = t.e.source;
    p.seed = r.seed();
    p.realisation = 1;
    ensemble::write_checkpoint(path, ensemble::make_checkpoint(r, p, 0.0));
    written = true;
    return false;
  });
  REQUIRE(written);
  ensemble::Checkpoint c = ensemble::read_checkpoint(path);
  CHECK(c.dynamic.force_rebuild);
  CHECK(c.dynamic.rows.rows() < c.particles.size());  // the list of before the fill
  ensemble::RealisationRunner resumed = test::resume_from(t.e, 1, std::move(c));
  CHECK(resumed.run().is_static);
  CHECK(a.simulation().step_count() == resumed.simulation().step_count());
  test::check_same_particles(a.simulation().particles(), resumed.simulation().particles());
}

TEST_CASE("a state round-trips through HDF5 with its contact network, walls and provenance") {
  Tiny t;
  const std::string dir = test::scratch("state_roundtrip");
  auto s = tiny_state(t.e);
  s.record.packing_fraction = 0.81;
  s.record.coordination = 3.25;
  REQUIRE(!s.contacts.empty());
  const std::string path = dir + "/state.h5";
  ensemble::write_state(path, s);
  ensemble::write_xdmf(dir + "/state.xdmf", path, s);
  const auto r = ensemble::read_state(path);
  CHECK(r.provenance.experiment == t.e.source);
  CHECK(r.provenance.seed == s.provenance.seed);
  CHECK(r.provenance.code_version == ensemble::code_version());
  CHECK(r.is_static);
  CHECK(r.message == s.message);
  CHECK(r.record.packing_fraction == 0.81);
  CHECK(r.record.coordination == 3.25);
  CHECK(test::same_bits(r.particles.x, s.particles.x));
  CHECK(test::same_bits(r.particles.id, s.particles.id));
  CHECK(test::same_bits(r.particles.flags, s.particles.flags));
  REQUIRE(r.contacts.size() == s.contacts.size());
  std::size_t wall_contacts = 0;
  for (std::size_t k = 0; k < r.contacts.size(); ++k) {
    CHECK(r.contacts[k].i == s.contacts[k].i);
    CHECK(r.contacts[k].j == s.contacts[k].j);
    CHECK(r.contacts[k].wall == (s.contacts[k].j < 0 ? s.contacts[k].wall : -1));
    CHECK(r.contacts[k].fnz == s.contacts[k].fnz);
    CHECK(r.contacts[k].ftx == s.contacts[k].ftx);
    CHECK(r.contacts[k].overlap == s.contacts[k].overlap);
    wall_contacts += r.contacts[k].j < 0;
  }
  CHECK(wall_contacts > 0);  // the floor carries the pile
  REQUIRE(r.walls.size() == 3);
  CHECK(r.walls[0].name == "floor");
  CHECK(r.wall_forces[0][2] == s.wall_forces[0][2]);
  CHECK(r.wall_forces[0][2] > 0);
  // the XDMF sidecar points ParaView at the datasets
  const std::string x = test::read_text(dir + "/state.xdmf");
  CHECK(contains(x, "state.h5:/particles/x"));
  CHECK(contains(x, "NumberOfElements=\"" + std::to_string(s.particles.size()) + "\""));
  CHECK(contains(x, "Name=\"radius\""));
}

namespace {

using test::python_with_h5py;
using test::run_h5py;

// Replaces dataset `name` of `group` by `values` (a damaged or foreign layout).
template <class T>
void replace_dataset(const std::string& file, const std::string& group, const std::string& name,
                     const std::vector<T>& values, std::size_t cols = 1) {
  auto f = io::h5::File::open(file, true);
  auto g = f.root().group(group);
  g.remove(name);
  g.write(name, values, cols);
  f.close();
}

enum class Kind { state, checkpoint };

// A damage done to a copy of a good file and what the reader must say about it: every
// fragment, with "@" standing for the damaged file's path.
struct Damage {
  const char* what;
  std::function<bool(const std::string& bad, Kind kind, std::size_t n)> apply;  // false: skip
  std::vector<std::string> expect;
  std::optional<Kind> only = std::nullopt;
};

std::string expand(const std::string& fragment, const std::string& path) {
  const auto at = fragment.find('@');
  return at == std::string::npos ? fragment
                                 : fragment.substr(0, at) + path + fragment.substr(at + 1);
}

void set_root_attribute(const std::string& file, const std::string& name, std::int64_t v) {
  auto f = io::h5::File::open(file, true);
  f.root().set_attribute(name, v);
  f.close();
}

}  // namespace

TEST_CASE(
    "damaged, truncated, foreign and newer states and checkpoints are rejected naming the file "
    "and the problem") {
  Tiny t;
  const std::string dir = test::scratch("state_damage");
  const std::string python = python_with_h5py();
  const auto s = tiny_state(t.e);
  // a checkpoint mid-deposition (the 60th check point), with a neighbour list
  ensemble::RealisationRunner r(t.e, 1);
  int checks = 0;
  r.run([&](const ensemble::RealisationRunner& run) {
    if (++checks < 60) return true;
    ensemble::Provenance p;
    p.experiment = t.e.source;
    p.seed = run.seed();
    p.realisation = 1;
    ensemble::write_checkpoint(dir + "/checkpoint.h5", ensemble::make_checkpoint(run, p, 0.5));
    return false;
  });
  ensemble::write_state(dir + "/state.h5", s);
  const std::string good[2] = {dir + "/state.h5", dir + "/checkpoint.h5"};
  REQUIRE_NOTHROW(ensemble::read_checkpoint(good[1]));
  REQUIRE(!ensemble::read_checkpoint(good[1]).dynamic.rows.j.empty());

  // h5py rewrites the file in its own layout (its default format: no metadata checksums,
  // contiguous datasets without Fletcher32), with /particles/x as float32 when asked
  const std::string h5py_copy = R"(import sys, h5py
src, dst = h5py.File(sys.argv[1], 'r'), h5py.File(sys.argv[2], 'w')
as_f4 = sys.argv[3] == 'f4'
def attrs(a, b):
    for k, v in a.attrs.items():
        b.attrs[k] = v
def copy(a, b):
    attrs(a, b)
    for name, obj in a.items():
        if isinstance(obj, h5py.Group):
            copy(obj, b.create_group(name))
        else:
            data = obj[()]
            if as_f4 and obj.name == '/particles/x':
                data = data.astype('f4')
            attrs(obj, b.create_dataset(name, data=data))
copy(src, dst)
)";
  // the file rewritten by h5py_copy; "f4" also stores /particles/x as float32
  const auto h5py_rewrite = [&](std::string mode) {
    return [&, mode](const std::string& bad, Kind, std::size_t) {
      if (python.empty()) return false;
      const std::string src = bad + ".src";
      fs::rename(bad, src);
      return run_h5py(python, h5py_copy, src + " " + bad + " " + mode);
    };
  };
  const Damage damages[] = {
      {"a flipped byte in a dataset's payload (Fletcher32)",
       [](const std::string& bad, Kind, std::size_t) {
         test::flip_byte(bad, payload_offset(bad, "particles", "vz"));
         return true;
       },
       {"@: /particles/vz", "checksum"}},
      {"a flipped byte in an attribute (object header checksum)",
       [](const std::string& bad, Kind, std::size_t) {
         const std::string bytes = test::read_text(bad);
         const auto at = bytes.find("tiny_box");  // inside the experiment attribute
         REQUIRE(at != std::string::npos);
         test::flip_byte(bad, at + 2);
         return true;
       },
       {"@", "checksum"}},
      {"truncated to half",
       [](const std::string& bad, Kind, std::size_t) {
         fs::resize_file(bad, fs::file_size(bad) / 2);
         return true;
       },
       {"@", "truncated"}},
      {"the last byte missing",
       [](const std::string& bad, Kind, std::size_t) {
         fs::resize_file(bad, fs::file_size(bad) - 1);
         return true;
       },
       {"@", "truncated"}},
      {"only the superblock left",
       [](const std::string& bad, Kind, std::size_t) {
         fs::resize_file(bad, 96);
         return true;
       },
       {"@: "}},
      {"an empty file",
       [](const std::string& bad, Kind, std::size_t) {
         fs::resize_file(bad, 0);
         return true;
       },
       {"@: not a readable HDF5 file"}},
      {"a text file",
       [](const std::string& bad, Kind, std::size_t) {
         std::ofstream(bad, std::ios::trunc) << "x y z\n1 2 3\n";
         return true;
       },
       {"@: not a readable HDF5 file (truncated, damaged or of another format)"}},
      {"a missing file",
       [](const std::string& bad, Kind, std::size_t) {
         fs::remove(bad);
         return true;
       },
       {"@: cannot open the file (missing or unreadable)"}},
      {"an HDF5 file from another program",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::create(bad);
         f.root().write("data", std::vector<double>{1, 2, 3});
         f.close();
         return true;
       },
       {"@: not a forceline file (no 'format' attribute"}},
      {"h5py's layout, /particles/x as float32",
       h5py_rewrite("f4"),
       {"@: /particles/x: expected float64 elements"}},
      {"h5py's layout, the same values (contiguous, no checksum)",
       h5py_rewrite("f8"),
       {"@: /", ": not chunked (forceline stores data in chunks with a Fletcher32 checksum"}},
      {"/particles a dataset, not a group",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         f.root().remove("particles");
         f.root().write("particles", std::vector<double>{1, 2, 3});
         f.close();
         return true;
       },
       {"@: /particles: cannot open the group (not a group"}},
      {"/particles/x a table, not a column",
       [](const std::string& bad, Kind, std::size_t n) {
         replace_dataset(bad, "particles", "x", std::vector<double>(2 * n, 0.0), 2);
         return true;
       },
       {"@: /particles/x: expected a 1-D dataset"}},
      {"the other kind of forceline file",
       [&](const std::string& bad, Kind kind, std::size_t) {
         fs::copy_file(good[kind == Kind::state ? 1 : 0], bad,
                       fs::copy_options::overwrite_existing);
         return true;
       },
       {"@: is a 'forceline-"}},
      {"a newer schema version",
       [](const std::string& bad, Kind, std::size_t) {
         set_root_attribute(bad, "schema_version", ensemble::kSchemaVersion + 1);
         return true;
       },
       {"@: schema version " + std::to_string(ensemble::kSchemaVersion + 1) +
        " is newer than this forceline's"}},
      {"schema version 0",
       [](const std::string& bad, Kind, std::size_t) {
         set_root_attribute(bad, "schema_version", 0);
         return true;
       },
       {"@: invalid schema version 0"}},
      {"an experiment attribute nested 5000 levels deep",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         f.root().set_attribute("experiment", std::string(5000, '[') + std::string(5000, ']'));
         f.close();
         return true;
       },
       {"@: /: attribute 'experiment': JSON nested deeper than 64 levels"}},
      {"a missing dataset",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         f.root().group("particles").remove("wy");
         f.close();
         return true;
       },
       {"@: /particles/wy: missing dataset"}},
      {"a missing group",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         f.root().remove("walls");
         f.close();
         return true;
       },
       {"@: /walls: missing group"}},
      {"a missing attribute",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         f.root().remove_attribute("time");
         f.close();
         return true;
       },
       {"@: /: missing attribute 'time'"}},
      {"a dataset of the wrong element type",
       [](const std::string& bad, Kind, std::size_t n) {
         replace_dataset(bad, "particles", "id", std::vector<double>(n, 1.0));
         return true;
       },
       {"@: /particles/id: expected int64 elements"}},
      {"datasets of inconsistent lengths",
       [](const std::string& bad, Kind, std::size_t n) {
         replace_dataset(bad, "particles", "mass", std::vector<double>(n - 1, 1.0));
         return true;
       },
       {"@: /particles/mass: ", " values, expected "}},
      {"a contact naming a particle that does not exist",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         const auto m = f.root().group("contacts").read<std::int32_t>("i_index").size();
         f.close();
         replace_dataset(bad, "contacts", "i_index", std::vector<std::int32_t>(m, 1 << 30));
         return true;
       },
       {"@: /contacts: contact 0 refers to a particle or wall that does not exist"},
       Kind::state},
      {"a neighbour pair naming a row that does not exist",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         const auto m = f.root().group("neighbors").read<std::int32_t>("j").size();
         f.close();
         replace_dataset(bad, "neighbors", "j", std::vector<std::int32_t>(m, 999999));
         return true;
       },
       {"@: /neighbors/j: pair 0 refers to row 999999"},
       Kind::checkpoint},
      {"a neighbour pair naming its own row or an earlier one",
       [](const std::string& bad, Kind, std::size_t) {
         auto f = io::h5::File::open(bad, true);
         const auto m = f.root().group("neighbors").read<std::int32_t>("j").size();
         f.close();
         if (m == 0) return false;
         replace_dataset(bad, "neighbors", "j", std::vector<std::int32_t>(m, 0));
         return true;
       },
       {"@: /neighbors/j: pair 0 of row ", " refers to row 0, not to one after it"},
       Kind::checkpoint},
      {"a random-number generator state that does not parse",
       [](const std::string& bad, Kind, std::size_t) {
         replace_dataset(bad, "depositor", "rng_state", std::vector<std::uint8_t>{'4', '2', 'x'});
         return true;
       },
       {"@: /depositor/rng_state: not a valid random-number generator state"},
       Kind::checkpoint},
  };
  int checked = 0;
  for (const Kind kind : {Kind::state, Kind::checkpoint}) {
    const std::string& src = good[kind == Kind::state ? 0 : 1];
    const std::size_t n =
        kind == Kind::state ? s.particles.size() : ensemble::read_checkpoint(src).particles.size();
    for (const auto& d : damages) {
      if (d.only && *d.only != kind) continue;
      const std::string name = std::string(kind == Kind::state ? "state" : "checkpoint") + "_" +
                               std::to_string(checked) + ".h5";
      const std::string bad = dir + "/" + name;
      fs::copy_file(src, bad, fs::copy_options::overwrite_existing);
      INFO(name << ": " << std::string(d.what));
      if (!d.apply(bad, kind, n)) continue;
      const std::string m = error_of([&] {
        if (kind == Kind::state)
          ensemble::read_state(bad);
        else
          ensemble::read_checkpoint(bad);
      });
      INFO("message: " << m);
      CHECK(!m.empty());
      for (const auto& frag : d.expect) CHECK(contains(m, expand(frag, bad)));
      ++checked;
    }
  }
  MESSAGE(checked << " damaged files rejected");
  CHECK(checked >= 40);
  // a damaged payload leaves the header readable: what a summary reads still works
  const std::string flipped = dir + "/flipped_header.h5";
  fs::copy_file(good[0], flipped);
  test::flip_byte(flipped, payload_offset(flipped, "particles", "vz"));
  CHECK(error_of([&] { ensemble::read_state_header(flipped); }).empty());
}

TEST_CASE("h5py reads a state with the documented schema") {
  const std::string python = python_with_h5py();
  if (python.empty()) return;
  Tiny t;
  const std::string dir = test::scratch("h5py");
  const auto s = tiny_state(t.e);
  ensemble::write_state(dir + "/state.h5", s);
  const std::string script = dir + "/read.py";
  std::ofstream(script) << R"(import sys, json, h5py
def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)
f = h5py.File(sys.argv[1], 'r')
assert text(f.attrs['format']) == 'forceline-state', f.attrs['format']
assert int(f.attrs['schema_version']) == 1
e = json.loads(text(f.attrs['experiment']))
assert e['name'] == 'tiny_box'
assert 'd_p' in text(f.attrs['units'])
n = f['particles/x'].shape[0]
for name in ['x', 'y', 'z', 'vx', 'vy', 'vz', 'radius', 'mass', 'id', 'flags', 'fx']:
    assert f['particles/' + name].shape == (n,), name
    assert f['particles/' + name].fletcher32, name
m = f['contacts/i_id'].shape[0]
assert m > 0
assert f['contacts/fn'].shape == (m, 3) and f['contacts/ft'].shape == (m, 3) and f['contacts/normal'].shape == (m, 3)
ids = set(int(i) for i in f['particles/id'][:])
walls = json.loads(text(f['walls'].attrs['names']))
assert walls == ['floor', 'left', 'right']
for i, j, w in zip(f['contacts/i_id'][:], f['contacts/j_id'][:], f['contacts/wall'][:]):
    assert int(i) in ids
    assert (int(j) == -1 and 0 <= int(w) < len(walls)) or (int(j) in ids and int(w) == -1)
assert f['walls/force'].shape == (3, 3) and f['walls/force'][0, 2] > 0
print('h5py ok', n, 'particles', m, 'contacts')
)";
  const std::string out = dir + "/py.txt";
  const int rc =
      std::system((python + " " + script + " " + dir + "/state.h5 > " + out + " 2>&1").c_str());
  INFO(test::read_text(out));
  CHECK(rc == 0);
  CHECK(contains(test::read_text(out), "h5py ok"));
}

TEST_CASE("shards partition the realisations round-robin") {
  using ensemble::shard_realisations;
  CHECK(shard_realisations(7, 1, 3) == std::vector<std::int64_t>{0, 3, 6});
  CHECK(shard_realisations(7, 3, 3) == std::vector<std::int64_t>{2, 5});
  CHECK(shard_realisations(2, 1, 1) == std::vector<std::int64_t>{0, 1});
  CHECK_THROWS_AS(shard_realisations(4, 0, 2), std::invalid_argument);
  CHECK_THROWS_AS(shard_realisations(4, 3, 2), std::invalid_argument);
}
