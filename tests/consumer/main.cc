// Loads a clip, resamples it to 30 fps and prints one joint's world position at every new key:
//   consumer FILE.glb JOINT
#include <cstdio>
#include <string>
#include <vector>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/sample/pose.h"
#include "skelpipe/stages/resample.h"

int main(int argc, char** argv) {
  if (argc != 3) return std::fprintf(stderr, "usage: consumer FILE.glb JOINT\n"), 2;
  auto asset = skelpipe::io::read_gltf(argv[1]);
  if (!asset) return std::fprintf(stderr, "%s\n", asset.error().message().c_str()), 1;
  const skelpipe::Scene& scene = asset->scene;
  std::size_t joint = 0;
  while (joint < scene.nodes.size() && scene.nodes[joint].name != argv[2]) ++joint;
  if (joint == scene.nodes.size() || scene.animations.empty()) return std::fprintf(stderr, "no %s or no clip\n", argv[2]), 1;
  skelpipe::ResampleOptions options;
  options.fps = 30;
  auto clip = skelpipe::resample_clip(scene, scene.animations[0], options);
  if (!clip) return std::fprintf(stderr, "%s\n", clip.error().message().c_str()), 1;
  auto times = skelpipe::resample_times(scene.animations[0], options);
  skelpipe::PoseSampler sampler(scene, &clip->animation);
  skelpipe::Pose pose;
  std::vector<skelpipe::Mat4> world;
  for (double t : *times) {
    sampler.sample(t, pose);
    sampler.world_transforms(pose, world);
    std::printf("%.6f %.9f %.9f %.9f\n", t, world[joint][3][0], world[joint][3][1], world[joint][3][2]);
  }
}
