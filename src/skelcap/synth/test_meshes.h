// Analytic meshes for tests and benchmarks of the renderer: an icosphere, a
// cube, and CapsuleWalker, a stick figure of capsules that walks a circle and
// has exact truth joints (a stand-in for the MakeHuman actor wherever the
// body's realism does not matter).
#pragma once

#include <array>
#include <vector>

#include "skelcap/core/types.h"
#include "skelcap/synth/mesh_sequence.h"

namespace skelcap {

struct TestMesh {
  std::vector<Vec3> vertices;                 // #V
  std::vector<std::array<int, 3>> triangles;  // #T, outward (right-hand) orientation
};

// Unit sphere (radius 1, centre 0) by `level` 1:4 subdivisions of the
// icosahedron: 20 * 4^level triangles, vertices on the sphere. level in [0, 7].
TestMesh MakeIcosphere(int level);
// The cube [-1, 1]^3: 8 vertices, 12 triangles.
TestMesh MakeCube();

struct CapsuleWalkerOptions {
  int num_frames = 40;           // >= 1
  double fps = 27.0;             // > 0
  double height_m = 1.75;        // standing height (floor to crown); [1, 2.5]
  double circle_radius_m = 1.2;  // radius of the walked circle around the origin; >= 0
  double speed_m_s = 1.0;        // walking speed along the circle; >= 0
  int rings = 6;                 // capsule tessellation: latitude rings per half; [2, 32]
  int segments = 16;             // longitude segments; [3, 64]
  void Check() const;
};

// A figure of 14 capsules (torso, head, shoulders, hips, upper arms,
// forearms, thighs, shins, feet) on the 15 joints of core/joints.h, walking
// counter-clockwise on a circle with swinging legs and arms. Materials: head
// skin with hair on top, torso and arms shirt, legs trousers, feet shoes.
// The truth joints are the capsule end points (head = centre of the head
// sphere), so every joint lies inside the body.
class CapsuleWalker final : public MeshSequence {
 public:
  explicit CapsuleWalker(const CapsuleWalkerOptions& options);
  int NumFrames() const override { return options_.num_frames; }
  double Fps() const override { return options_.fps; }
  const std::vector<std::array<int, 3>>& Triangles() const override { return triangles_; }
  const std::vector<BodyMaterial>& TriangleMaterials() const override { return materials_; }
  void Pose(int frame, std::vector<Vec3>* vertices_in_world, JointPositions* joints) const override;
  BodyDimensions Dimensions() const override;

 private:
  struct Capsule {
    int joint_a, joint_b;  // end joints (kNumJoints = the foot tip)
    double radius_m;
    BodyMaterial material;
  };
  JointPositions Joints(int frame, Vec3* toe_l, Vec3* toe_r) const;

  CapsuleWalkerOptions options_;
  std::vector<Capsule> capsules_;
  // Unit capsule template: per vertex, the end (0 = a, 1 = b), the axial
  // and the radial coefficient and the longitude.
  struct TemplateVertex {
    int end;
    double axial, radial, lon;
  };
  std::vector<TemplateVertex> template_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<BodyMaterial> materials_;
};

}  // namespace skelcap
