// SPDX-License-Identifier: Apache-2.0
#pragma once
// The avatar's colour (avatar.hpp, fuse_avatar_head; private to core/src/avatar/): the scanned
// head's colours carried onto the fused avatar, the body given the person's skin tone measured on
// the neck, and the two blended across the seam.

#include "booth/core/avatar.hpp"
#include "booth/core/colour.hpp"

namespace booth::core::avatar_parts {

// The skin tone of a prepared head: the per-channel median colour of its vertices within
// 0.06 m of its neck loop (the neck and the jaw below the face's features). Preconditions: one
// colour per vertex of head.mesh, a neck loop.
[[nodiscard]] Rgb8 neck_skin_tone(const PreparedHead& head);

// The avatar's colours: each vertex takes the colour of the closest point of the aligned head
// (its scanned colours) or of the body (the skin tone), and the vertices within 0.03 m of the
// seam are smoothed so that no edge shows. Precondition: head aligned onto the body's neck
// (align_head_to_template), one colour per vertex. O((V + F) log F).
[[nodiscard]] VertexColours colour_avatar(const TriMesh& avatar, const PreparedHead& head,
                                          const TriMesh& body, Rgb8 skin_tone);

}  // namespace booth::core::avatar_parts
