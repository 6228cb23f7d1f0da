// One 640x480 stereo pair of seed 000's scene with the default noise and blur, on one core.
// Acceptance: under 8 ms median (--benchmark_repetitions=5).
#include "sim/render/render.h"
#include "tests/sim/render/scenes.h"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

namespace {

void BM_RenderStereoPair(benchmark::State& state) {
  cv::setNumThreads(1);  // one core, as the acceptance point asks
  const sim::SceneGeometry g = sim::test::JohnnieScene();
  const guidance::StereoCamera cam{
      guidance::CameraIntrinsics::FromFov(640, 480, guidance::DegToRad(55), guidance::DegToRad(42)), 0.24};
  const Eigen::Isometry3d X_WC = sim::test::CameraAt({0.8, 0.1, 1.7}, 0.0, guidance::DegToRad(35));
  sim::RenderOptions o;  // image_sigma 2, blur 0.7, supersample 2
  o.supersample = static_cast<int>(state.range(0));
  std::uint64_t seed = 1;
  for (auto _ : state) {
    sim::StereoImages st = sim::RenderStereo(g, cam, X_WC, o, seed++);
    benchmark::DoNotOptimize(st.left.data);
    benchmark::DoNotOptimize(st.right.data);
  }
}
BENCHMARK(BM_RenderStereoPair)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
