// SPDX-License-Identifier: Apache-2.0
#pragma once
// A head painted procedurally (issue 17): the bundled head scan has no colour, so the tests and
// the demo paint it as a person would look (skin, hair, brows, lips, eyes), the regions placed in
// head-normalised coordinates (head_frame.hpp: x to the person's left, y up from the chin, z
// forward from the nose tip, one unit the chin-to-crown height), as the feature-mask presets are.
// The painted head is the colour truth that the virtual Kinect's RGB camera films and that the
// reconstruction's colour is measured against.
//
// Regions, in head coordinates (adult proportions, fitted on the bundled head like
// config/masks/presets/default-face.toml): the eyes at (+-0.135, 0.43) on the face (sclera, iris,
// pupil), the brows above them, the lips at (0, 0.165), the hair above a hairline that falls from
// 0.80 at the forehead to 0.35 at the back of the head (the ears left as skin), and the skin
// elsewhere with a blush on the cheeks. Edges are blended over 0.5% of the height, and the skin
// and hair carry a small deterministic mottle, so that the colour has texture at the scale of the
// Kinect's pixels. Deterministic: the same mesh, frame and palette give the same colours.

#include <string>
#include <string_view>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

struct HeadPalette {
  std::string name;
  Rgb8 skin, blush, hair, brows, lips, sclera, iris, pupil;
};

// The palettes the booth ships, by name: "light", "medium", "dark" (skin tones from light to
// dark, each with its own hair and eyes). The first is the default.
[[nodiscard]] const std::vector<HeadPalette>& head_palettes();
// The palette named `name`; std::invalid_argument naming the choices when there is none.
[[nodiscard]] const HeadPalette& head_palette(std::string_view name);

// Which region a vertex was painted as (the one with the largest weight at it).
enum class PaintRegion { kSkin, kHair, kBrows, kLips, kSclera, kIris, kPupil };
[[nodiscard]] std::string_view to_string(PaintRegion r);

struct PaintedHead {
  VertexColours colours;             // one per vertex of the mesh
  std::vector<PaintRegion> regions;  // one per vertex
};

// Paints every vertex of `mesh` from its position in `frame`'s head coordinates. O(V).
[[nodiscard]] PaintedHead paint_head(const TriMesh& mesh, const HeadFrame& frame,
                                     const HeadPalette& palette);

}  // namespace booth::core
