#include "skelcap/synth/rasterizer.h"

#include "skelcap/core/error.h"

namespace skelcap {

void RasterOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(near_m) && near_m > 0.0,
                  "rasterizer: near_m = " << near_m << " must be > 0");
}

void RasterBuffers::Reset(int width, int height, bool z_buffer) {
  SKELCAP_REQUIRE(width > 0 && height > 0,
                  "rasterizer: image size " << width << "x" << height << " must be positive");
  mask.create(height, width);
  mask.setTo(0);
  if (!z_buffer) {
    depth.release();
    triangle.release();
    barycentric.release();
    return;
  }
  depth.create(height, width);
  depth.setTo(std::numeric_limits<float>::infinity());
  triangle.create(height, width);
  triangle.setTo(-1);
  barycentric.create(height, width);
  barycentric.setTo(cv::Scalar(0, 0));
}

RasterSummary RasterizeMesh(const Camera& camera, const std::vector<Vec3>& vertices_in_world,
                            const std::vector<std::array<int, 3>>& triangles,
                            const RasterOptions& options, RasterBuffers* buffers,
                            RasterWorkspace* workspace) {
  options.Check();
  SKELCAP_CHECK(buffers != nullptr);
  const int width = camera.width, height = camera.height;
  SKELCAP_REQUIRE(buffers->mask.cols == width && buffers->mask.rows == height,
                  "rasterizer: camera " << camera.name << " is " << width << "x" << height
                                        << " but the buffers are " << buffers->mask.cols << "x"
                                        << buffers->mask.rows << "; call Reset()");
  const bool z = options.z_buffer;
  SKELCAP_REQUIRE(!z || (buffers->depth.size() == buffers->mask.size() &&
                         buffers->triangle.size() == buffers->mask.size() &&
                         buffers->barycentric.size() == buffers->mask.size()),
                  "rasterizer: camera " << camera.name
                                        << ": z-buffer requested but the buffers were Reset() "
                                           "without it");
  RasterWorkspace local;
  RasterWorkspace& ws = workspace ? *workspace : local;
  const int num_vertices = static_cast<int>(vertices_in_world.size());
  ws.pixel.resize(num_vertices);
  ws.depth.resize(num_vertices);
  for (int i = 0; i < num_vertices; ++i) {
    const Vec3 pc = camera.cam_from_world * vertices_in_world[i];
    ws.depth[i] = pc.z();
    // Points behind the camera are never drawn (near test below); avoid
    // evaluating the distortion polynomial on them.
    ws.pixel[i] = pc.z() > 0.0 ? camera.IdealFromNormalized(camera.DistortNormalized(
                                     Vec2(pc.x() / pc.z(), pc.y() / pc.z())))
                               : Vec2(0.0, 0.0);
  }

  RasterSummary summary;
  summary.triangles = static_cast<int64_t>(triangles.size());
  uint8_t* mask = buffers->mask.ptr<uint8_t>();
  float* depth = z ? buffers->depth.ptr<float>() : nullptr;
  int* tri_id = z ? buffers->triangle.ptr<int>() : nullptr;
  cv::Vec2f* bary = z ? buffers->barycentric.ptr<cv::Vec2f>() : nullptr;
  SKELCAP_CHECK(buffers->mask.isContinuous());
  for (size_t t = 0; t < triangles.size(); ++t) {
    const std::array<int, 3>& tri = triangles[t];
    for (int k = 0; k < 3; ++k) {
      SKELCAP_REQUIRE(tri[k] >= 0 && tri[k] < num_vertices,
                      "rasterizer: triangle " << t << " has vertex index " << tri[k]
                                              << " outside [0, " << num_vertices << ")");
    }
    const double z0 = ws.depth[tri[0]], z1 = ws.depth[tri[1]], z2 = ws.depth[tri[2]];
    if (!(z0 >= options.near_m && z1 >= options.near_m && z2 >= options.near_m)) {
      ++summary.triangles_near;
      continue;
    }
    const double iz0 = 1.0 / z0, iz1 = 1.0 / z1, iz2 = 1.0 / z2;
    int64_t covered = 0;
    const int id = static_cast<int>(t);
    const bool ok = RasterizeTriangle(
        ws.pixel[tri[0]], ws.pixel[tri[1]], ws.pixel[tri[2]], width, height,
        [&](int col, int row, double w0, double w1, double w2) {
          const size_t i = static_cast<size_t>(row) * width + col;
          ++covered;
          summary.foreground_pixels += mask[i] == 0;
          mask[i] = 255;
          if (!z) return;
          // 1/z is affine in screen space; barycentrics are made
          // perspective-correct by weighting with 1/z_k.
          const double inv_depth = w0 * iz0 + w1 * iz1 + w2 * iz2;
          const double d = 1.0 / inv_depth;
          if (d < depth[i]) {
            depth[i] = static_cast<float>(d);
            tri_id[i] = id;
            bary[i] = cv::Vec2f(static_cast<float>(w1 * iz1 * d), static_cast<float>(w2 * iz2 * d));
          }
        });
    if (!ok) {
      ++summary.triangles_outside;
      continue;
    }
    summary.fragments += covered;
    summary.triangles_drawn += covered > 0;
  }
  return summary;
}

}  // namespace skelcap
