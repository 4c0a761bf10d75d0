// HDF5 + XDMF field files: exact round trip, layout, and errors that name the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "compare/fields/field_io.hpp"

namespace silo {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(SILOFLOW_BINARY_DIR) / "test-output" / "field_io";
  fs::create_directories(dir);
  return dir / name;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

FieldSet sample_fields() {
  FieldSet s;
  s.grid = FieldGrid{5, 3, -2.5, 0.0, 1.0, 0.5};
  Field vx{"sqrt(g d)", "velocity x", {}, {}};
  Field vy{"sqrt(g d)", "velocity y", {}, {}};
  for (std::size_t k = 0; k < s.grid.size(); ++k) {
    vx.value.push_back(0.1 * static_cast<double>(k) + 1.0 / 3.0);
    vy.value.push_back(-std::exp(-static_cast<double>(k)));
    vy.stderr_value.push_back(1e-3 * static_cast<double>(k + 1));
  }
  vx.value[7] = std::numeric_limits<double>::quiet_NaN();
  vy.value[0] = -0.0;
  s.fields["vx"] = vx;
  s.fields["vy"] = vy;
  s.fields["phi"] = Field{"1", "", std::vector<double>(s.grid.size(), 0.84), {}};
  return s;
}

std::vector<NamedTable> sample_tables() {
  return {NamedTable{"base_stress", {"x", "sigma_yy", "stderr"}, {"d", "rho g d", "rho g d"},
                     {{-1.5, -0.5, 0.5}, {10.1, 11.2, 12.3}, {0.1, 0.2, 0.3}}},
          NamedTable{"transition", {"x", "y_t"}, {"d", "d"},
                     {{0.5, 1.5}, {23.0, std::numeric_limits<double>::quiet_NaN()}}},
          NamedTable{"empty", {"a"}, {"1"}, {{}}}};
}

void expect_same(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(same_bits(a[k], b[k])) << "entry " << k;
}

TEST(FieldIo, RoundTripIsExact) {
  const fs::path path = scratch("round_trip.h5");
  const FieldSet original = sample_fields();
  const nlohmann::json meta = {{"case", {{"name", "silo"}, {"orifice", 14.0}}}, {"Q", 58.25}};
  write_fields_h5(path, original, meta, sample_tables());

  nlohmann::json meta_back;
  std::vector<NamedTable> tables_back;
  const FieldSet back = read_fields_h5(path, &meta_back, &tables_back);

  EXPECT_EQ(meta_back, meta);
  EXPECT_EQ(back.grid.nx, original.grid.nx);
  EXPECT_EQ(back.grid.ny, original.grid.ny);
  EXPECT_TRUE(same_bits(back.grid.x0, original.grid.x0));
  EXPECT_TRUE(same_bits(back.grid.y0, original.grid.y0));
  EXPECT_TRUE(same_bits(back.grid.dx, original.grid.dx));
  EXPECT_TRUE(same_bits(back.grid.dy, original.grid.dy));
  ASSERT_EQ(back.fields.size(), original.fields.size());
  for (const auto& [name, f] : original.fields) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(back.has(name));
    const Field& g = back.at(name);
    EXPECT_EQ(g.unit, f.unit);
    EXPECT_EQ(g.description, f.description);
    expect_same(g.value, f.value);
    expect_same(g.stderr_value, f.stderr_value);
  }

  const auto tables = sample_tables();
  ASSERT_EQ(tables_back.size(), tables.size());
  for (std::size_t t = 0; t < tables.size(); ++t) {
    EXPECT_EQ(tables_back[t].name, tables[t].name);
    EXPECT_EQ(tables_back[t].column_names, tables[t].column_names);
    EXPECT_EQ(tables_back[t].units, tables[t].units);
    ASSERT_EQ(tables_back[t].columns.size(), tables[t].columns.size());
    for (std::size_t c = 0; c < tables[t].columns.size(); ++c) {
      expect_same(tables_back[t].columns[c], tables[t].columns[c]);
    }
  }
  // Atomic write: nothing left beside the file but the file and its XDMF.
  for (const auto& entry : fs::directory_iterator(path.parent_path())) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

TEST(FieldIo, WritesXdmfBesideTheFile) {
  const fs::path path = scratch("fields.h5");
  write_fields_h5(path, sample_fields(), nlohmann::json::object());
  const fs::path xmf = xdmf_path_for(path);
  EXPECT_EQ(xmf.filename(), "fields.xmf");
  std::ifstream in(xmf);
  ASSERT_TRUE(in) << xmf;
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  EXPECT_NE(s.find("Version=\"3.0\""), std::string::npos);
  EXPECT_NE(s.find("TopologyType=\"3DCoRectMesh\" Dimensions=\"1 4 6\""), std::string::npos) << s;
  EXPECT_NE(s.find(">0 0 -2.5<"), std::string::npos) << s;      // origin z y x
  EXPECT_NE(s.find(">1 0.5 1<"), std::string::npos) << s;       // spacing dz dy dx
  EXPECT_NE(s.find("Center=\"Cell\""), std::string::npos);
  EXPECT_NE(s.find("Dimensions=\"3 5\""), std::string::npos);   // cells ny nx
  for (const char* ref : {"fields.h5:/fields/vx<", "fields.h5:/fields/vy<",
                          "fields.h5:/fields/vy_stderr<", "fields.h5:/fields/phi<"}) {
    EXPECT_NE(s.find(ref), std::string::npos) << ref;
  }
}

TEST(FieldIo, RejectsInconsistentInput) {
  FieldSet bad = sample_fields();
  bad.fields["vx"].value.pop_back();
  EXPECT_THROW(write_fields_h5(scratch("bad.h5"), bad, {}), std::invalid_argument);

  FieldSet clash = sample_fields();
  clash.fields["vy_stderr"] = clash.fields["phi"];
  EXPECT_THROW(write_fields_h5(scratch("bad.h5"), clash, {}), std::invalid_argument);

  FieldSet slash = sample_fields();
  slash.fields["a/b"] = slash.fields["phi"];
  EXPECT_THROW(write_fields_h5(scratch("bad.h5"), slash, {}), std::invalid_argument);

  auto tables = sample_tables();
  tables[0].columns[1].pop_back();
  EXPECT_THROW(write_fields_h5(scratch("bad.h5"), sample_fields(), {}, tables),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(scratch("bad.h5")));
}

TEST(FieldIo, ReadErrorsNameTheFile) {
  const fs::path missing = scratch("does_not_exist.h5");
  try {
    read_fields_h5(missing);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
  const fs::path junk = scratch("junk.h5");
  std::ofstream(junk) << "not an HDF5 file";
  EXPECT_THROW(read_fields_h5(junk), std::runtime_error);
}

}  // namespace
}  // namespace silo
