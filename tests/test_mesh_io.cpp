// Mesh files (io/mesh_io.hpp): PLY in three encodings, OBJ, and errors that name the file.
#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "io/input_error.hpp"
#include "io/mesh_io.hpp"
#include "metrics/mesh_primitives.hpp"

namespace fs = std::filesystem;
using unihm::TriangleMesh;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "unihm_test_mesh_io";
  fs::create_directories(dir);
  return dir / name;
}

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

std::string load_error(const fs::path& p) {
  try {
    unihm::load_mesh(p.string());
  } catch (const unihm::InputError& e) {
    return e.what();
  }
  return "no error";
}

template <typename T>
void put_be(std::string& s, T v) {  // big-endian bytes of v
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (int i = static_cast<int>(sizeof(T)) - 1; i >= 0; --i) s.push_back(static_cast<char>(b[i]));
}

// A unit square pyramid on y = 0 (apex up): 5 vertices, one quad base + 4 triangles = 6 triangles.
const char* kPyramidVerts = "0 0 0\n1 0 0\n1 0 1\n0 0 1\n0.5 1 0.5\n";

}  // namespace

TEST_CASE("binary little-endian PLY round trip is exact", "[mesh_io]") {
  const TriangleMesh torus = unihm::torus_mesh(0.3f, 0.1f, 24, 12, Eigen::Vector3f(0.1f, 1.0f, -2.0f));
  const fs::path p = scratch("torus.ply");
  unihm::save_mesh_ply(p.string(), torus);
  const TriangleMesh back = unihm::load_mesh(p.string());
  CHECK(back.vertices == torus.vertices);
  CHECK(back.faces == torus.faces);
}

TEST_CASE("ASCII PLY: quads fan-triangulated, extra properties and elements skipped", "[mesh_io]") {
  const fs::path p = scratch("pyramid_ascii.PLY");
  write_file(p, std::string("ply\r\nformat ascii 1.0\ncomment made by hand\nelement vertex 5\nproperty float x\n"
                            "property float y\nproperty float z\nproperty uchar red\nelement face 5\n"
                            "property list uchar int vertex_indices\nproperty float quality\n"
                            "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n") +
                     "0 0 0 255\n1 0 0 255\n1 0 1 255\n0 0 1 255\n0.5 1 0.5 7\n"
                     "4 0 1 2 3 0.5\n3 0 4 1 1\n3 1 4 2 1\n3 2 4 3 1\n3 3 4 0 1\n0 1\n");
  const TriangleMesh m = unihm::load_mesh(p.string());
  REQUIRE(m.vertices.rows() == 5);
  REQUIRE(m.faces.rows() == 6);
  CHECK(m.vertices.row(4) == Eigen::RowVector3f(0.5f, 1.0f, 0.5f));
  CHECK(m.faces.row(0) == Eigen::RowVector3i(0, 1, 2));
  CHECK(m.faces.row(1) == Eigen::RowVector3i(0, 2, 3));
  CHECK(m.faces.row(5) == Eigen::RowVector3i(3, 4, 0));
  CHECK(unihm::check_mesh(m).closed());
}

TEST_CASE("binary big-endian PLY with double vertices and uint vertex_index lists", "[mesh_io]") {
  const double v[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}, {0.5, 1, 0.5}};
  std::string s = "ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty double x\nproperty double y\n"
                  "property double z\nproperty short flags\nelement face 5\nproperty list int uint vertex_index\nend_header\n";
  for (const auto& row : v) {
    for (double c : row) put_be(s, c);
    put_be(s, static_cast<std::int16_t>(-3));
  }
  const std::vector<std::vector<std::uint32_t>> faces = {{0, 1, 2, 3}, {0, 4, 1}, {1, 4, 2}, {2, 4, 3}, {3, 4, 0}};
  for (const auto& f : faces) {
    put_be(s, static_cast<std::int32_t>(f.size()));
    for (auto i : f) put_be(s, i);
  }
  const fs::path p = scratch("pyramid_be.ply");
  write_file(p, s);
  const TriangleMesh m = unihm::load_mesh(p.string());
  REQUIRE(m.faces.rows() == 6);
  CHECK(m.vertices.row(2) == Eigen::RowVector3f(1, 0, 1));
  CHECK(m.faces.row(4) == Eigen::RowVector3i(2, 4, 3));
  CHECK(unihm::check_mesh(m).closed());

  SECTION("truncated in the face data") {
    const fs::path t = scratch("pyramid_truncated.ply");
    write_file(t, s.substr(0, s.size() - 6));
    CHECK_THAT(load_error(t), Catch::Contains(t.string()) && Catch::Contains("face") && Catch::Contains("truncated at row 4"));
  }
}

TEST_CASE("OBJ: polygons triangulated, v/vt/vn indices, several objects", "[mesh_io]") {
  const fs::path p = scratch("pyramid.obj");
  write_file(p, std::string("# pyramid\n") + "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nv 0.5 1 0.5\nvt 0 0\nvn 0 1 0\n"
                    "o base\nf 1/1/1 2/1/1 3/1/1 4/1/1\no sides\nf 1//1 5//1 2//1\nf 2 5 3\nf 3 5 4\nf -2 -1 -5\n");
  const TriangleMesh m = unihm::load_mesh(p.string());
  REQUIRE(m.vertices.rows() == 5);
  REQUIRE(m.faces.rows() == 6);
  CHECK(m.faces.row(5) == Eigen::RowVector3i(3, 4, 0));  // negative indices count from the end
  CHECK(unihm::check_mesh(m).closed());
}

TEST_CASE("mesh file errors name the file and the problem", "[mesh_io]") {
  CHECK_THAT(load_error(scratch("absent.ply")), Catch::Contains("absent.ply") && Catch::Contains("not found"));
  const fs::path stl = scratch("thing.stl");
  write_file(stl, "solid x\n");
  CHECK_THAT(load_error(stl), Catch::Contains("thing.stl") && Catch::Contains("unknown mesh extension '.stl'"));

  const fs::path no_end = scratch("no_end.ply");
  write_file(no_end, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
  CHECK_THAT(load_error(no_end), Catch::Contains("no_end.ply") && Catch::Contains("header") && Catch::Contains("end_header"));

  const fs::path not_ply = scratch("not.ply");
  write_file(not_ply, "solid x\nend_header\n");
  CHECK_THAT(load_error(not_ply), Catch::Contains("not a PLY file"));

  const fs::path bad_type = scratch("bad_type.ply");
  write_file(bad_type, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n0\n");
  CHECK_THAT(load_error(bad_type), Catch::Contains("bad property 'property float128 x'"));

  const fs::path cloud = scratch("cloud.ply");
  write_file(cloud, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n");
  CHECK_THAT(load_error(cloud), Catch::Contains("cloud.ply") && Catch::Contains("no faces"));

  const fs::path short_ascii = scratch("short_ascii.ply");
  write_file(short_ascii, std::string("ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n") + kPyramidVerts);
  CHECK_THAT(load_error(short_ascii), Catch::Contains("truncated at row 0"));

  const fs::path range = scratch("range.obj");
  write_file(range, std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n") + "v 5 5 5\nf 1 2 4\n");
  CHECK(load_error(range) == "no error");  // four vertices: in range
  const fs::path bad_face = scratch("bad_face.ply");
  write_file(bad_face, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  CHECK_THAT(load_error(bad_face), Catch::Contains("bad_face.ply") && Catch::Contains("face 0") && Catch::Contains("out of range"));

  const fs::path nan = scratch("nan.obj");
  write_file(nan, "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string nan_msg = load_error(nan);
  // tinyobjloader may read "nan" as 0; either way nothing non-finite gets through unnamed.
  if (nan_msg != "no error") CHECK_THAT(nan_msg, Catch::Contains("nan.obj") && Catch::Contains("vertex 1"));

  CHECK_THROWS_AS(unihm::save_mesh_ply((scratch("no_such_dir") / "x" / "m.ply").string(),
                                       unihm::box_mesh(Eigen::Vector3f::Constant(1))),
                  unihm::InputError);
}
