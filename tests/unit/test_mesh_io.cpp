// SPDX-License-Identifier: Apache-2.0
// read_mesh / write_mesh: round trips, polygon triangulation, the bundled scans, index stability on
// non-manifold input, and one MeshIoError per kind of bad file, each naming the file and reason.

#include <gtest/gtest.h>
#include <unistd.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;

class MeshIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("booth-mesh-io-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path file(const std::string& name, const std::string& bytes) const {
    fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  fs::path path(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The message of the MeshIoError that reading p throws, or a test failure.
std::string read_error(const fs::path& p) {
  try {
    read_mesh(p);
  } catch (const MeshIoError& e) {
    return e.what();
  }
  ADD_FAILURE() << "read_mesh(" << p << ") did not throw";
  return {};
}

// Expects reading p to fail with "<path>: read: ..." containing every one of `reasons`.
void expect_read_error(const fs::path& p, std::initializer_list<const char*> reasons) {
  const std::string msg = read_error(p);
  EXPECT_EQ(msg.rfind(p.string() + ": read: ", 0), 0u) << msg;
  for (const char* r : reasons) {
    EXPECT_NE(msg.find(r), std::string::npos) << "'" << r << "' in: " << msg;
  }
}

std::string le_float(float v) {
  std::string s(4, '\0');
  std::memcpy(s.data(), &v, 4);
  if constexpr (std::endian::native == std::endian::big) {
    std::reverse(s.begin(), s.end());
  }
  return s;
}
std::string le_int(std::int32_t v) {
  std::string s(4, '\0');
  std::memcpy(s.data(), &v, 4);
  if constexpr (std::endian::native == std::endian::big) {
    std::reverse(s.begin(), s.end());
  }
  return s;
}

// A tetrahedron whose coordinates need all of a float's digits to survive a text round trip, plus
// one vertex no face uses (index-stable reading must keep it).
TriMesh awkward_tetrahedron() {
  TriMesh m = test::tetrahedron();
  m.positions[0] = {0.1f, -1.0e-7f, 3.4028235e38f};
  m.positions[1] = {1.0f / 3.0f, 123456.789f, -2.5f};
  m.positions.push_back({7.0f, 8.0f, 9.0f});
  return m;
}

void expect_same(const TriMesh& a, const TriMesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    EXPECT_EQ(a.positions[i], b.positions[i]) << "vertex " << i;  // bit-exact, not approximate
  }
  EXPECT_EQ(a.faces, b.faces);
}

// ---- round trips -------------------------------------------------------------------------------

TEST_F(MeshIo, BinaryPlyRoundTripIsExact) {
  const TriMesh m = awkward_tetrahedron();
  write_mesh(path("t.ply"), m);
  EXPECT_TRUE(slurp(path("t.ply")).starts_with("ply\nformat binary_little_endian 1.0\n"));
  expect_same(read_mesh(path("t.ply")), m);
  EXPECT_FALSE(fs::exists(path("t.ply.tmp")));
}

TEST_F(MeshIo, AsciiPlyRoundTripIsExact) {
  const TriMesh m = awkward_tetrahedron();
  write_mesh(path("t.ply"), m, {.binary = false, .columns = {}});
  EXPECT_TRUE(slurp(path("t.ply")).starts_with("ply\nformat ascii 1.0\n"));
  expect_same(read_mesh(path("t.ply")), m);
}

TEST_F(MeshIo, ObjRoundTripIsExact) {
  const TriMesh m = awkward_tetrahedron();
  write_mesh(path("t.obj"), m);
  expect_same(read_mesh(path("t.obj")), m);
  // OBJ numbers vertices from 1.
  EXPECT_NE(slurp(path("t.obj")).find("\nf 1 2 3\n"), std::string::npos);
}

TEST_F(MeshIo, RoundTripOfAGrid) {
  const TriMesh m = test::grid(4);  // 25 vertices, 32 faces
  write_mesh(path("g.ply"), m);
  write_mesh(path("g.obj"), m);
  expect_same(read_mesh(path("g.ply")), m);
  expect_same(read_mesh(path("g.obj")), m);
}

TEST_F(MeshIo, WriteReplacesAnExistingFile) {
  file("t.ply", "old contents");
  write_mesh(path("t.ply"), test::tetrahedron());
  EXPECT_EQ(read_mesh(path("t.ply")).face_count(), 4u);
  EXPECT_FALSE(fs::exists(path("t.ply.tmp")));
}

TEST_F(MeshIo, OpenMeshReadsWhatWeWrite) {
  // Interoperability: another PLY reader agrees with our writer on a well-formed mesh.
  const TriMesh m = test::icosphere(1);  // 42 vertices, 80 faces
  write_mesh(path("s.ply"), m);
  OpenMesh::TriMesh_ArrayKernelT<> om;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(om, path("s.ply").string()));
  EXPECT_EQ(om.n_vertices(), 42u);
  EXPECT_EQ(om.n_faces(), 80u);
}

// ---- polygons ----------------------------------------------------------------------------------

TEST_F(MeshIo, OffQuadIsTriangulatedAsAFan) {
  const fs::path p = file("house.off",
                          "OFF\n"
                          "# a unit square as one quad, a roof triangle on top\n"
                          "5 2 0\n"
                          "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 2 0\n"
                          "4 0 1 2 3\n"
                          "3 3 2 4 255 0 0\n");  // a face colour after the indices is ignored
  const TriMesh m = read_mesh(p);
  EXPECT_EQ(m.vertex_count(), 5u);
  // The quad becomes (0 1 2) (0 2 3), then the roof: 2 + 1 = 3 triangles.
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}, {0, 2, 3}, {3, 2, 4}}));
  EXPECT_EQ(m.positions[4], Vec3f(0.5f, 2.0f, 0.0f));
}

TEST_F(MeshIo, ObjQuadsAndPentagonAreFans) {
  const fs::path p = file("poly.obj",
                          "# two quads and a pentagon, in the syntaxes OBJ allows\n"
                          "mtllib none.mtl\no poly\n"
                          "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 0.5 0 1.0\n"
                          "vt 0 0\nvn 0 0 1\ns off\n"
                          "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
                          "f 2//1 5//1 6//1 3//1\n"
                          "f -3 -1 6 3 2\n");  // relative: -3 is vertex 5, -1 is vertex 7
  const TriMesh m = read_mesh(p);
  EXPECT_EQ(m.vertex_count(), 7u);
  // 2 + 2 + 3 = 7 triangles, fans from each polygon's first vertex, 0-based.
  EXPECT_EQ(m.faces,
            (std::vector<Face>{
                {0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}, {4, 6, 5}, {4, 5, 2}, {4, 2, 1}}));
}

TEST_F(MeshIo, AsciiPlyWithExtraPropertiesAndAQuad) {
  const fs::path p = file("q.ply",
                          "ply\r\nformat ascii 1.0\r\ncomment CRLF line ends\r\n"
                          "element vertex 4\r\nproperty float nx\r\nproperty double x\r\n"
                          "property float y\r\nproperty float z\r\nproperty uchar red\r\n"
                          "element face 1\r\nproperty list uchar uint vertex_index\r\n"
                          "property int flags\r\nend_header\r\n"
                          "9 0 0 0 255\r\n9 1 0 0 255\r\n9 1 1 0 255\r\n9 0 1 0 255\r\n"
                          "4 0 1 2 3 7\r\n");
  const TriMesh m = read_mesh(p);
  EXPECT_EQ(m.positions[2], Vec3f(1.0f, 1.0f, 0.0f));  // x, y, z found among the other properties
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}, {0, 2, 3}}));
}

TEST_F(MeshIo, BigEndianBinaryPly) {
  auto be_float = [](float v) {
    std::string s = le_float(v);
    std::reverse(s.begin(), s.end());
    return s;
  };
  auto be_short = [](std::int16_t v) {
    return std::string{static_cast<char>((v >> 8) & 0xff), static_cast<char>(v & 0xff)};
  };
  std::string body;
  for (float v : {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.5f, 0.0f}) {
    body += be_float(v);
  }
  body += std::string{'\x03'} + be_short(0) + be_short(1) + be_short(2);
  const fs::path p = file("be.ply",
                          "ply\nformat binary_big_endian 1.0\nelement vertex 3\n"
                          "property float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar short vertex_indices\nend_header\n" +
                              body);
  const TriMesh m = read_mesh(p);
  EXPECT_EQ(m.positions[2], Vec3f(0.0f, 1.5f, 0.0f));
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}}));
}

// ---- the bundled scans -------------------------------------------------------------------------

TEST(MeshIoData, IgeaHeadReadsWholeAndClosed) {
  const auto start = std::chrono::steady_clock::now();
  const TriMesh m = read_mesh(test::data_path("igea-head.ply"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RecordProperty("read_seconds", std::to_string(seconds));  // a record, not a timed assertion
  // The counts tests/data/README.md gives for the file.
  EXPECT_EQ(m.vertex_count(), 134345u);
  EXPECT_EQ(m.face_count(), 268686u);
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.boundary_edges, 0u) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.non_manifold_vertices, 0u);
  // A closed triangle mesh has E = 3F / 2.
  EXPECT_EQ(r.edges, 268686u * 3 / 2);
}

TEST(MeshIoData, IgeaHeadAgreesWithOpenMesh) {
  // On a well-formed file OpenMesh's reader keeps file order, so both readers must agree exactly.
  const TriMesh m = read_mesh(test::data_path("igea-head.ply"));
  OpenMesh::TriMesh_ArrayKernelT<> om;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(om, test::data_path("igea-head.ply").string()));
  ASSERT_EQ(om.n_vertices(), m.vertex_count());
  ASSERT_EQ(om.n_faces(), m.face_count());
  std::size_t differing = 0;
  for (const auto v : om.vertices()) {
    const auto& p = om.point(v);
    const Vec3f& q = m.positions[static_cast<std::size_t>(v.idx())];
    if (p[0] != q.x() || p[1] != q.y() || p[2] != q.z()) {
      ++differing;
    }
  }
  for (const auto f : om.faces()) {
    const Face& t = m.faces[static_cast<std::size_t>(f.idx())];
    auto h = om.halfedge_handle(f);
    // OpenMesh may start a face at another corner: compare as a rotation.
    std::array<std::uint32_t, 3> o{};
    for (auto& i : o) {
      i = static_cast<std::uint32_t>(om.from_vertex_handle(h).idx());
      h = om.next_halfedge_handle(h);
    }
    const bool same = (o == t) || (o == Face{t[1], t[2], t[0]}) || (o == Face{t[2], t[0], t[1]});
    if (!same) {
      ++differing;
    }
  }
  EXPECT_EQ(differing, 0u);
}

TEST(MeshIoData, MakehumanBodyQuadsBecomeTriangles) {
  const TriMesh m = read_mesh(test::data_path("makehuman-body.obj"));
  // tests/data/README.md: 13,380 vertices, 13,378 quads; two triangles per quad.
  EXPECT_EQ(m.vertex_count(), 13380u);
  EXPECT_EQ(m.face_count(), 2u * 13378u);
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.boundary_edges, 0u) << r.summary();
  EXPECT_EQ(r.components, 1u) << r.summary();
}

// ---- defects the reader keeps for the cleaner --------------------------------------------------

TEST_F(MeshIo, KeepsThreeFacesOnOneEdgeWithTheFilesIndices) {
  // OpenMesh would re-add the third face on copies of its vertices (8 vertices, not 5).
  const fs::path p = file("fin.off",
                          "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n"
                          "3 0 1 2\n3 1 0 3\n3 0 1 4\n");
  const TriMesh m = read_mesh(p);
  EXPECT_EQ(m.vertex_count(), 5u);
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}));
  EXPECT_EQ(check_topology(m).non_manifold_edges, 1u);
}

TEST_F(MeshIo, KeepsFlippedNeighboursAndRepeatedVertices) {
  const fs::path p = file("flip.obj",
                          "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\n"
                          "f 1 2 3\nf 1 2 4\n"  // both run 1 -> 2: inconsistent orientation
                          "f 1 1 2\n");         // repeats a vertex: kept, the cleaner drops it
  const TriMesh m = read_mesh(p);
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}, {0, 1, 3}, {0, 0, 1}}));
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.inconsistent_edges, 1u);
  EXPECT_EQ(r.degenerate_faces, 1u);
}

// ---- bad files ---------------------------------------------------------------------------------

const char* const kPlyHead =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

TEST_F(MeshIo, MissingFile) {
  expect_read_error(path("nothing.ply"), {"no such file"});
}

TEST_F(MeshIo, DirectoryIsUnreadable) {
  fs::create_directory(path("dir.ply"));
  expect_read_error(path("dir.ply"), {"is a directory"});
}

TEST_F(MeshIo, UnknownExtension) {
  const fs::path p = file("scan.stl", "solid x\n");
  expect_read_error(p, {"unknown extension '.stl'", ".ply, .obj, .off"});
  EXPECT_THROW(format_from_path(p), MeshIoError);
  EXPECT_EQ(format_from_path("HEAD.PLY"), MeshFormat::kPly);  // case-insensitive
  EXPECT_EQ(format_from_path("a/b.Obj"), MeshFormat::kObj);
  EXPECT_EQ(format_from_path("c.off"), MeshFormat::kOff);
}

TEST_F(MeshIo, EmptyFile) {
  expect_read_error(file("empty.obj", ""), {"empty file"});
}

TEST_F(MeshIo, BinaryPlyCutInHalf) {
  const std::string whole = slurp(test::data_path("igea-head.ply"));
  const fs::path p = file("half.ply", whole.substr(0, whole.size() / 2));
  // 5,105,371 bytes: a 313-byte header, 134,345 * 12 vertex bytes, then 13 bytes per face; half
  // the file ends inside the faces.
  expect_read_error(p, {"truncated", "268686 faces", "ends inside face"});
}

TEST_F(MeshIo, BinaryPlyWithoutEndHeader) {
  expect_read_error(file("cut.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"),
                    {"truncated", "end_header"});
}

TEST_F(MeshIo, AsciiPlyEndsBeforeTheDeclaredVertices) {
  // The header declares 3 vertices; the file ends after two.
  expect_read_error(file("short.ply", std::string(kPlyHead) + "0 0 0\n1 0 0\n"),
                    {"truncated", "declares 3 vertices", "ends after 2"});
}

TEST_F(MeshIo, AsciiPlyWithFewerVertexLinesThanDeclared) {
  // Vertex 2 is missing, so the face line is read where vertex 2 should be: line 12 has 4 values
  // for 3 properties.
  expect_read_error(file("few.ply", std::string(kPlyHead) + "0 0 0\n1 0 0\n3 0 1 2\n"),
                    {"line 12", "vertex 2 has 4 values"});
}

TEST_F(MeshIo, DataAfterTheLastElement) {
  expect_read_error(file("long.ply", std::string(kPlyHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
                                                             "3 0 2 1\n"),
                    {"line 14", "data after the last element"});
  expect_read_error(file("long.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n"),
                    {"line 7", "data after the last of the 1 faces"});
}

TEST_F(MeshIo, OffEndsBeforeTheDeclaredFaces) {
  expect_read_error(file("short.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                    {"truncated", "declares 2 faces", "ends after 1"});
}

TEST_F(MeshIo, GarbageBytes) {
  std::string noise;
  for (int i = 0; i < 256; ++i) {
    noise += static_cast<char>((i * 73 + 11) & 0xff);
  }
  expect_read_error(file("noise.ply", noise), {"not a PLY file"});
  expect_read_error(file("noise.off", noise), {"not an OFF file"});
  expect_read_error(file("noise.obj", "v 0 0 0\n" + std::string("v \0\x01", 4) + noise),
                    {"line 2", "byte 0x00 is not text"});
  expect_read_error(file("text.off", "hello world\n"), {"not an OFF file", "'hello'"});
  expect_read_error(file("bad.ply", std::string(kPlyHead) + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n"),
                    {"line 11", "vertex 1", "'zero' is not a number"});
  expect_read_error(file("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n"),
                    {"line 4", "face 0", "'x' is not a vertex reference"});
}

TEST_F(MeshIo, FaceIndexOutOfRange) {
  expect_read_error(file("oor.ply", std::string(kPlyHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
                    {"line 13", "face 0 references vertex 7, but the file has 3 vertices"});
  expect_read_error(file("neg.ply", std::string(kPlyHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
                    {"face 0 references vertex -1, but the file has 3 vertices"});
  expect_read_error(file("oor.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 3\n"),
                    {"line 7", "face 1 references vertex 3, but the file has 3 vertices"});
  // OBJ's indices are 1-based and echoed as written.
  expect_read_error(file("oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n"),
                    {"line 5", "face 1 references vertex 4, but the file has 3 vertices"});
  expect_read_error(file("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"),
                    {"references vertex 0", "start at 1"});
  expect_read_error(file("rel.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n"),
                    {"line 3", "vertex -3, but only 2 vertices precede it"});
  // Binary, little-endian: vertex 9 of 3.
  std::string body;
  for (int i = 0; i < 9; ++i) {
    body += le_float(static_cast<float>(i));
  }
  body += std::string{'\x03'} + le_int(0) + le_int(1) + le_int(9);
  expect_read_error(
      file("oor-bin.ply",
           "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
           "property float y\nproperty float z\nelement face 1\n"
           "property list uchar int vertex_indices\nend_header\n" +
               body),
      {"face 0 references vertex 9, but the file has 3 vertices"});
}

TEST_F(MeshIo, FaceWithFewerThanThreeVertices) {
  expect_read_error(file("two.ply", std::string(kPlyHead) + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
                    {"face 0 has 2 vertices; a face needs at least 3"});
  expect_read_error(file("two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n"),
                    {"line 3", "face 0 has 2 vertices"});
}

TEST_F(MeshIo, NonFiniteCoordinates) {
  expect_read_error(file("nan.ply", std::string(kPlyHead) + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
                    {"line 11", "vertex 1 has a non-finite coordinate (y = nan)"});
  expect_read_error(file("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 -inf\nf 1 2 3\n"),
                    {"line 3", "vertex 2 has a non-finite coordinate (z = -inf)"});
  expect_read_error(file("inf.off", "OFF\n3 1 0\ninf 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                    {"vertex 0 has a non-finite coordinate (x = inf)"});
  expect_read_error(file("big.off", "OFF\n3 1 0\n0 0 0\n1e39 0 0\n0 1 0\n3 0 1 2\n"),
                    {"vertex 1 has x = 1e+39, beyond the float range"});
  // FLT_MAX is 3.40282347e38 and values up to half an ulp above it round to it (the round trips
  // above write FLT_MAX as 3.4028235e38); 3.4028236e38 is past that and would round to infinity.
  expect_read_error(file("big.obj", "v 0 0 0\nv 1 0 0\nv 0 3.4028236e38 0\nf 1 2 3\n"),
                    {"vertex 2 has y = 3.40282e+38, beyond the float range"});
  std::string body;
  for (float v :
       {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, std::numeric_limits<float>::quiet_NaN(), 0.0f}) {
    body += le_float(v);
  }
  body += std::string{'\x03'} + le_int(0) + le_int(1) + le_int(2);
  expect_read_error(
      file("nan-bin.ply",
           "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
           "property float y\nproperty float z\nelement face 1\n"
           "property list uchar int vertex_indices\nend_header\n" +
               body),
      {"vertex 2 has a non-finite coordinate (y = nan)"});
}

TEST_F(MeshIo, NoFaces) {
  expect_read_error(file("cloud.ply",
                         "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                         "property float y\nproperty float z\nend_header\n0 0 0\n"),
                    {"no faces", "vertex 1"});
  expect_read_error(file("zero.ply",
                         "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                         "property float y\nproperty float z\nelement face 0\n"
                         "property list uchar int vertex_indices\nend_header\n0 0 0\n"),
                    {"no faces"});
  expect_read_error(file("cloud.obj", "v 0 0 0\nv 1 0 0\n"), {"no faces", "2 vertices"});
  expect_read_error(file("cloud.off", "OFF\n1 0 0\n0 0 0\n"), {"no faces"});
}

// Found by fuzz_mesh_ply: instances of an element without properties take no bytes, so a binary
// body read 44444444444444 of them, one loop turn each, for hours.
TEST_F(MeshIo, AnElementWithoutPropertiesIsRefused) {
  std::string body;
  for (float v : {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}) {
    body += le_float(v);
  }
  body += std::string{'\x03'} + le_int(0) + le_int(1) + le_int(2);
  const std::string faces =
      "property float x\nproperty float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  expect_read_error(file("empty-element.ply",
                         "ply\nformat binary_little_endian 1.0\n"
                         "element junk 3\nelement vertex 3\n" +
                             faces + body),
                    {"declares 3 'junk' elements but no properties"});
  expect_read_error(file("many.ply",
                         "ply\nformat binary_little_endian 1.0\n"
                         "element rtex 44444444444444\nelement vertex 3\n" +
                             faces + body),
                    {"declares 44444444444444 'rtex' elements but no properties"});
  // Without instances it holds nothing to read, and the file reads as before.
  EXPECT_EQ(read_mesh(file("none.ply",
                           "ply\nformat binary_little_endian 1.0\n"
                           "element junk 0\nelement vertex 3\n" +
                               faces + body))
                .faces.size(),
            1u);
}

TEST_F(MeshIo, UnsupportedVariants) {
  expect_read_error(file("b.off", "OFF BINARY\n"), {"binary OFF is not supported"});
  expect_read_error(file("4.off", "4OFF\n1 1 0\n0 0 0 1\n"), {"'4OFF'", "not supported"});
  expect_read_error(file("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"),
                    {"header line 2", "unknown format 'binary_middle_endian'"});
}

// Every prefix and many single-byte corruptions of small valid files must read as a valid mesh or
// throw MeshIoError: no crash, no other exception, and never a face out of range.
TEST_F(MeshIo, CorruptedFilesNeverCrash) {
  TriMesh quad;
  quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.faces = {{0, 1, 2}, {0, 2, 3}};
  write_mesh(path("bin.ply"), quad);
  write_mesh(path("asc.ply"), quad, {.binary = false, .columns = {}});
  write_mesh(path("txt.obj"), quad);
  const std::string off = "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  file("txt.off", off);
  std::size_t reads = 0, accepted = 0;
  for (const char* name : {"bin.ply", "asc.ply", "txt.obj", "txt.off"}) {
    const std::string good = slurp(path(name));
    std::vector<std::string> variants;
    for (std::size_t n = 0; n < good.size(); ++n) {
      variants.push_back(good.substr(0, n));
    }
    for (std::size_t i = 0; i < good.size(); ++i) {
      for (const char c : {'\0', '\xff', '\x80', '9', '-', ' ', '\n', 'e'}) {
        std::string v = good;
        v[i] = c;
        variants.push_back(v);
      }
    }
    const fs::path p = path(std::string("fuzz") + fs::path(name).extension().string());
    file(p.filename().string(), good);
    for (const std::string& v : variants) {
      // Overwritten in place, not truncated and rewritten: freeing and reallocating the block
      // thousands of times costs seconds on a filesystem mounted with online discard.
      std::fstream(p, std::ios::in | std::ios::out | std::ios::binary) << v;
      fs::resize_file(p, v.size());
      ++reads;
      try {
        const TriMesh m = read_mesh(p);
        ++accepted;
        ASSERT_FALSE(m.faces.empty());
        for (const Face& f : m.faces) {
          for (const std::uint32_t i : f) {
            ASSERT_LT(i, m.positions.size());
          }
        }
        for (const Vec3f& q : m.positions) {
          ASSERT_TRUE(q.allFinite());
        }
      } catch (const MeshIoError& e) {
        ASSERT_EQ(std::string(e.what()).rfind(p.string() + ": read: ", 0), 0u) << e.what();
      }
    }
  }
  RecordProperty("reads", static_cast<int>(reads));
  RecordProperty("accepted", static_cast<int>(accepted));
}

// ---- write errors ------------------------------------------------------------------------------

TEST_F(MeshIo, WriteErrorsNameThePath) {
  auto write_error = [](const fs::path& p, const TriMesh& m) {
    try {
      write_mesh(p, m);
    } catch (const MeshIoError& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "write_mesh(" << p << ") did not throw";
    return std::string();
  };
  const TriMesh tet = test::tetrahedron();
  const fs::path nodir = path("no/such/dir/t.ply");
  std::string msg = write_error(nodir, tet);
  EXPECT_EQ(msg.rfind(nodir.string() + ": write: cannot create", 0), 0u) << msg;
  EXPECT_NE(msg.find("No such file or directory"), std::string::npos) << msg;

  msg = write_error(path("t.off"), tet);
  EXPECT_NE(msg.find("t.off: write: writing OFF is not supported"), std::string::npos) << msg;
  msg = write_error(path("t.stl"), tet);
  EXPECT_NE(msg.find("t.stl: write: unknown extension '.stl'"), std::string::npos) << msg;

  TriMesh bad = tet;
  bad.faces.push_back({0, 1, 4});
  msg = write_error(path("bad.ply"), bad);
  EXPECT_NE(msg.find("bad.ply: write: face 4 references vertex 4, but the mesh has 4 vertices"),
            std::string::npos)
      << msg;
  bad = tet;
  bad.positions[3].y() = std::numeric_limits<float>::infinity();
  msg = write_error(path("inf.obj"), bad);
  EXPECT_NE(msg.find("inf.obj: write: vertex 3 has a non-finite coordinate (y = inf)"),
            std::string::npos)
      << msg;
  EXPECT_FALSE(fs::exists(path("bad.ply")));
  EXPECT_FALSE(fs::exists(path("bad.ply.tmp")));
}

}  // namespace
}  // namespace booth::core
