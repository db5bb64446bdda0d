// MeshSequence: what the capture renderer (synth.h) needs of a moving body —
// a fixed triangle list with a material per triangle, posed vertices and the
// 15 truth joints per frame, and the body's dimensions. SyntheticActor
// (actor.h, the MakeHuman body moved by a BVH motion) is the production
// source (ActorSequence below); simple analytic figures (test_meshes.h) let
// the renderer be tested without it.
//
// World frame: metres, z up, floor z = 0 (core/types.h).
#pragma once

#include <array>
#include <vector>

#include "skelcap/core/joints.h"
#include "skelcap/core/types.h"
#include "skelcap/synth/actor.h"

namespace skelcap {

class MeshSequence {
 public:
  virtual ~MeshSequence() = default;
  virtual int NumFrames() const = 0;
  virtual double Fps() const = 0;
  // #T triangles (vertex index triples) and #T materials, fixed over frames.
  virtual const std::vector<std::array<int, 3>>& Triangles() const = 0;
  virtual const std::vector<BodyMaterial>& TriangleMaterials() const = 0;
  // Posed vertices (#V, world) and the truth joints at `frame` in
  // [0, NumFrames()). Safe to call concurrently from several threads.
  virtual void Pose(int frame, std::vector<Vec3>* vertices_in_world,
                    JointPositions* joints) const = 0;
  virtual BodyDimensions Dimensions() const = 0;
};

// Adapts a SyntheticActor (not owned; must outlive the adapter).
class ActorSequence final : public MeshSequence {
 public:
  explicit ActorSequence(const SyntheticActor* actor) : actor_(actor) {}
  int NumFrames() const override { return actor_->NumFrames(); }
  double Fps() const override { return actor_->Fps(); }
  const std::vector<std::array<int, 3>>& Triangles() const override { return actor_->Triangles(); }
  const std::vector<BodyMaterial>& TriangleMaterials() const override {
    return actor_->TriangleMaterials();
  }
  void Pose(int frame, std::vector<Vec3>* vertices_in_world,
            JointPositions* joints) const override {
    actor_->Pose(frame, vertices_in_world, joints);
  }
  BodyDimensions Dimensions() const override { return actor_->Dimensions(); }

 private:
  const SyntheticActor* actor_;
};

}  // namespace skelcap
