// score_detections (detector_eval.h) on hand-made rows, every figure worked
// out by hand; evaluate_detectors on a generated room (the oracle is exact).
#include "datnav/eval/detector_eval.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "datnav/scenes/primitive_room.h"
#include "test_files.h"

namespace datnav {
namespace {

int row(const char* category) { return *ai2thor_target_set().index(category); }

Detection present(float confidence, std::array<float, 4> box) {
  Detection d;
  d.present = true;
  d.confidence = confidence;
  d.box = box;
  return d;
}

TEST(DetectorEval, BoxIou) {
  EXPECT_NEAR(box_iou({0, 0, 2, 2}, {1, 1, 3, 3}), 1.0 / 7.0, 1e-12);
  EXPECT_DOUBLE_EQ(box_iou({0, 0, 2, 2}, {0, 0, 2, 2}), 1.0);
  EXPECT_DOUBLE_EQ(box_iou({0, 0, 2, 2}, {2, 0, 4, 2}), 0.0);  // touching edges
  EXPECT_DOUBLE_EQ(box_iou({0, 0, 40, 40}, {0, 0, 40, 20}), 0.5);
}

// Frame 0: Bowl [0,0,10,10] (100 px), Kettle [50,50,60,60] (100 px);
// frame 1: Bowl [0,0,40,40] (1600 px), Kettle as in frame 0; frame 2: Bowl [0,0,100,100] (10^4 px).
// Rows: frame 0 Bowl 0.9 exact, Sink 0.5 (no sink: false), Kettle 0.7 exact; frame 1
// Bowl 0.3 with IoU 0.5 (correct, not seen), Kettle 0.6 exact; frame 2 Kettle 0.8 (no kettle:
// false).
TEST(DetectorEval, FiguresMatchAHandCount) {
  const int bowl = row("Bowl"), kettle = row("Kettle"), sink = row("Sink");
  std::vector<FrameTruth> truth = {{{bowl, {0, 0, 10, 10}, 100}, {kettle, {50, 50, 60, 60}, 100}},
                                   {{bowl, {0, 0, 40, 40}, 1600}, {kettle, {50, 50, 60, 60}, 100}},
                                   {{bowl, {0, 0, 100, 100}, 10000}}};
  std::vector<Detections> rows(3, Detections(22));
  rows[0][bowl] = present(0.9f, {0, 0, 10, 10});
  rows[0][sink] = present(0.5f, {20, 20, 30, 30});
  rows[0][kettle] = present(0.7f, {50, 50, 60, 60});
  rows[1][bowl] = present(0.3f, {0, 0, 40, 20});
  rows[1][kettle] = present(0.6f, {50, 50, 60, 60});
  rows[2][kettle] = present(0.8f, {0, 0, 5, 5});
  const DetectionFigures f = score_detections(truth, rows, ai2thor_target_set());
  EXPECT_EQ(f.frames, 3);
  EXPECT_EQ(f.positives[bowl], 3);
  EXPECT_EQ(f.positives[kettle], 2);
  EXPECT_EQ(f.positives[sink], 0);
  // Bowl: 0.9 hit (P 1, R 1/3), 0.3 hit (P 1, R 2/3): AP 2/3.
  EXPECT_NEAR(f.ap[bowl], 2.0 / 3.0, 1e-12);
  // Kettle: 0.8 miss, 0.7 hit (P 1/2, R 1/2), 0.6 hit (P 2/3, R 1); interpolated
  // precision 2/3 at both recall steps: AP 2/3 (without interpolation 0.583).
  EXPECT_NEAR(f.ap[kettle], 2.0 / 3.0, 1e-12);
  EXPECT_EQ(f.ap[sink], -1);
  EXPECT_NEAR(f.mean_ap, 2.0 / 3.0, 1e-12);  // over Bowl and Kettle only
  EXPECT_EQ(f.size_positives, (std::array<int, 3>{3, 1, 1}));
  EXPECT_DOUBLE_EQ(f.recall[0], 1.0);  // the three small ones seen and correct
  EXPECT_DOUBLE_EQ(f.recall[1], 0.0);  // the medium bowl's row is below 0.4
  EXPECT_DOUBLE_EQ(f.recall[2], 0.0);  // the large bowl has no row
  EXPECT_NEAR(f.false_positives_per_frame, 2.0 / 3.0, 1e-12);  // sink 0.5, kettle 0.8
  EXPECT_EQ(f.present_rows, 6);
  // One row per bin: (|1-0.9| + |0-0.5| + |1-0.7| + |1-0.3| + |1-0.6| + |0-0.8|) / 6.
  EXPECT_NEAR(f.ece, 2.8 / 6.0, 1e-6);
}

// The same frames with instances under 200 pixels ignored: the small bowl and
// both kettles make no positive, and the rows on them are not scored.
TEST(DetectorEval, SmallInstancesCanBeIgnored) {
  const int bowl = row("Bowl"), kettle = row("Kettle");
  std::vector<FrameTruth> truth = {{{bowl, {0, 0, 10, 10}, 100}, {kettle, {50, 50, 60, 60}, 100}},
                                   {{bowl, {0, 0, 40, 40}, 1600}, {kettle, {50, 50, 60, 60}, 100}},
                                   {{bowl, {0, 0, 100, 100}, 10000}}};
  std::vector<Detections> rows(3, Detections(22));
  rows[0][bowl] = present(0.9f, {0, 0, 10, 10});      // on an ignored instance: not scored
  rows[0][kettle] = present(0.7f, {50, 50, 60, 60});  // ignored
  rows[1][bowl] = present(0.3f, {0, 0, 40, 20});      // correct
  rows[2][kettle] = present(0.8f, {0, 0, 5, 5});      // no kettle: false
  const DetectionFigures f = score_detections(truth, rows, ai2thor_target_set(), 0.4f, 200);
  EXPECT_EQ(f.positives[bowl], 2);
  EXPECT_EQ(f.positives[kettle], 0);
  EXPECT_NEAR(f.ap[bowl], 0.5, 1e-12);  // one hit at recall 1/2
  EXPECT_EQ(f.ap[kettle], -1);
  EXPECT_EQ(f.present_rows, 2);
  EXPECT_NEAR(f.false_positives_per_frame, 1.0 / 3.0, 1e-12);
  EXPECT_EQ(f.size_positives, (std::array<int, 3>{0, 1, 1}));
}

TEST(DetectorEval, TheOracleIsExactOnARenderedRoom) {
  const auto dir = testing::temp_folder();
  auto written =
      scenes::write_scene_folder(scenes::make_primitive_room({}), (dir / "room").string());
  ASSERT_TRUE(written) << written.error().message;
  DetectorEvalConfig c;
  c.frames = 12;
  c.render_size = 64;
  auto figures = evaluate_detectors(
      {(dir / "room").string()},
      {*parse_detector_spec("oracle"), *parse_detector_spec("noisy:miss=1,fp=0")}, c);
  ASSERT_TRUE(figures) << figures.error().message;
  ASSERT_EQ(figures->size(), 2u);
  const DetectionFigures& oracle = (*figures)[0];
  EXPECT_EQ(oracle.detector, "oracle");
  EXPECT_EQ(oracle.frames, 12);
  int positives = 0;
  for (int p : oracle.positives) positives += p;
  ASSERT_GT(positives, 0);
  EXPECT_DOUBLE_EQ(oracle.mean_ap, 1.0);  // every positive's box is exact, nothing else
  EXPECT_DOUBLE_EQ(oracle.false_positives_per_frame, 0.0);
  EXPECT_EQ(oracle.present_rows, positives);
  // Missing everything: no rows, AP 0.
  const DetectionFigures& blind = (*figures)[1];
  EXPECT_EQ(blind.present_rows, 0);
  EXPECT_DOUBLE_EQ(blind.mean_ap, 0.0);
  std::filesystem::remove_all(dir);
}

TEST(DetectorEval, BadInputIsRefused) {
  DetectorEvalConfig c;
  EXPECT_FALSE(evaluate_detectors({}, {DetectorSpec{}}, c));
  EXPECT_FALSE(evaluate_detectors({"/nonexistent/room"}, {}, c));
  auto missing = evaluate_detectors({"/nonexistent/room"}, {DetectorSpec{}}, c);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/room"), std::string::npos);
}

}  // namespace
}  // namespace datnav
