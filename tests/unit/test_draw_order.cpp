// SPDX-License-Identifier: Apache-2.0
// What the renderer does to a mesh before drawing it many times (ui/draw_order.hpp): the vertex
// cache order (Tipsify) and the choice of faces to cull.

#include "booth/ui/draw_order.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>

#include "test_support.hpp"

namespace {

using booth::core::Face;
using booth::ui::HiddenFaces;

// A face with its corners rotated so the smallest index comes first: the same face, same winding.
Face canonical(const Face& f) {
  const auto m = std::min_element(f.begin(), f.end()) - f.begin();
  return {f[std::size_t(m)], f[std::size_t((m + 1) % 3)], f[std::size_t((m + 2) % 3)]};
}

std::vector<Face> canonical_sorted(std::vector<Face> faces) {
  for (Face& f : faces) f = canonical(f);
  std::sort(faces.begin(), faces.end());
  return faces;
}

TEST(DrawOrder, FifoAcmrCountsMisses) {
  // One triangle: three misses for one face; two sharing an edge: four for two.
  const std::vector<Face> one{{0, 1, 2}};
  EXPECT_DOUBLE_EQ(booth::ui::fifo_acmr(one, 3, 16), 3.0);
  const std::vector<Face> two{{0, 1, 2}, {2, 1, 3}};
  EXPECT_DOUBLE_EQ(booth::ui::fifo_acmr(two, 4, 16), 2.0);
  // A cache of 3 forgets vertex 0 after 3 and 4 come in: 0 misses again.
  const std::vector<Face> three{{0, 1, 2}, {2, 3, 4}, {4, 0, 2}};
  EXPECT_DOUBLE_EQ(booth::ui::fifo_acmr(three, 5, 3), 7.0 / 3.0);
  EXPECT_DOUBLE_EQ(booth::ui::fifo_acmr({}, 0, 16), 0.0);
}

TEST(DrawOrder, CacheOrderKeepsEveryFaceAndItsWinding) {
  booth::core::TriMesh m = booth::test::icosphere(4);  // 5,120 faces, 2,562 vertices
  std::mt19937 rng(5);
  std::shuffle(m.faces.begin(), m.faces.end(), rng);  // no locality left
  const double shuffled = booth::ui::fifo_acmr(m.faces, m.positions.size(), 16);
  const std::vector<Face> ordered = booth::ui::cache_ordered_faces(m.faces, m.positions.size(), 16);
  ASSERT_EQ(ordered.size(), m.faces.size());
  EXPECT_EQ(canonical_sorted(ordered), canonical_sorted(m.faces));
  const double acmr = booth::ui::fifo_acmr(ordered, m.positions.size(), 16);
  // Shuffled, nearly every corner misses (about 2.9 of 3); Tipsify's paper reports 0.6-0.7 for
  // a 16-entry cache on closed meshes (the ideal for a large closed mesh is 0.5: V / F).
  EXPECT_GT(shuffled, 2.5);
  EXPECT_LT(acmr, 0.8) << "shuffled " << shuffled;
  EXPECT_GT(acmr, 0.5);
}

TEST(DrawOrder, CacheOrderOfNothingAndOfIsolatedVertices) {
  EXPECT_TRUE(booth::ui::cache_ordered_faces({}, 0).empty());
  // Vertices 0..2 are unused: the fan starts from the first vertex with faces.
  const std::vector<Face> faces{{3, 4, 5}, {5, 4, 6}};
  const std::vector<Face> ordered = booth::ui::cache_ordered_faces(faces, 7);
  EXPECT_EQ(canonical_sorted(ordered), canonical_sorted(faces));
}

TEST(DrawOrder, HiddenFacesOfClosedOpenAndInvertedMeshes) {
  booth::core::TriMesh sphere = booth::test::icosphere(2);
  EXPECT_EQ(booth::ui::hidden_faces(sphere), HiddenFaces::kBack);
  booth::core::TriMesh inverted = sphere;
  for (Face& f : inverted.faces) std::swap(f[1], f[2]);
  EXPECT_EQ(booth::ui::hidden_faces(inverted), HiddenFaces::kFront);
  booth::core::TriMesh open = sphere;
  open.faces.pop_back();  // a hole: the inside shows through it
  EXPECT_EQ(booth::ui::hidden_faces(open), HiddenFaces::kNone);
  booth::core::TriMesh mixed = sphere;
  std::swap(mixed.faces[0][1], mixed.faces[0][2]);  // closed but one face turned
  EXPECT_EQ(booth::ui::hidden_faces(mixed), HiddenFaces::kNone);
}

}  // namespace
