#include "polescan/calib/cylinder_target.h"

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "polescan/util/error.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

const std::string kTarget = std::string(POLESCAN_SOURCE_DIR) + "/datasets/targets/yamauchi2007-cylinder.json";

TEST(CylinderTarget, ThePapersCylinderLoads) {
  const CylinderTarget t = LoadCylinderTarget(kTarget);
  EXPECT_EQ(t.target_id, "yamauchi2007-cylinder");
  EXPECT_DOUBLE_EQ(t.diameter_mm, 415);
  EXPECT_DOUBLE_EQ(t.height_mm, 1800);
  EXPECT_EQ(t.columns, 26);
  EXPECT_EQ(t.rows, 36);
  EXPECT_NEAR(t.square_s_mm(), 50.144, 1e-3);
  EXPECT_NEAR(t.square_t_mm(), 50.0, 1e-9);
}

TEST(CylinderTarget, EveryWhiteSquareHasOneMarker) {
  const CylinderTarget t;
  std::set<std::pair<int, int>> squares;
  for (int m = 0; m < t.num_markers(); ++m) {
    int i = -1, j = -1;
    ASSERT_TRUE(t.chart().SquareOfMarker(m, &i, &j));
    EXPECT_EQ((i + j) % 2, 1) << "marker " << m << " is not on a white square";
    EXPECT_EQ((i * t.columns + j) / 2, m);
    squares.insert({i, j});
  }
  EXPECT_EQ(int(squares.size()), t.rows * t.columns / 2);
  int i = 0, j = 0;
  EXPECT_FALSE(t.chart().SquareOfMarker(t.num_markers(), &i, &j));
  EXPECT_FALSE(t.chart().SquareOfMarker(-1, &i, &j));
}

TEST(CylinderTarget, CornersLieOnTheCylinderInChartOrder) {
  const CylinderTarget t;
  for (int id = t.columns; id < t.num_corners(); ++id) {
    const Eigen::Vector3d p = t.CornerPoint(id);
    EXPECT_NEAR(p.head<2>().norm(), t.radius_mm(), 1e-9);
    const Eigen::Vector2d st = t.ChartCoordinates(p);
    EXPECT_NEAR(st.x(), t.CornerColumn(id) * t.square_s_mm(), 1e-9);
    EXPECT_NEAR(st.y(), t.CornerRow(id) * t.square_t_mm(), 1e-9);
    EXPECT_NEAR(t.NormalAt(p).dot(p.normalized().cwiseProduct(Eigen::Vector3d(1, 1, 0)).normalized()), 1, 1e-12);
  }
  EXPECT_EQ(t.CornerId(3, t.columns), t.CornerId(3, 0));  // the chart wraps
  EXPECT_FALSE(t.IsCorner(t.columns - 1));                // row 0 is the chart's edge, not a corner
  // A marker's corners lie inside its square, top-left first (t up, s right).
  const std::vector<Eigen::Vector2d> c = t.chart().MarkerCornersOnChart(0);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_LT(c[0].x(), c[1].x());
  EXPECT_GT(c[0].y(), c[3].y());
  EXPECT_NEAR((c[1] - c[0]).norm(), t.chart().marker_side_mm(), 1e-9);
}

TEST(CylinderTarget, BadFilesNameTheField) {
  const std::string dir = testing::FreshDir("calib", "target").string();
  const auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    return path;
  };
  const std::string good = R"({"format_name": "polescan-target", "format_version": "1.0.0", "target_id": "t",
      "description": "", "kind": "cylinder", "diameter_mm": 415, "height_mm": 1800,
      "chart": {"dictionary": "DICT_4X4_1000", "columns": 16, "rows": 22, "marker_fraction": 0.7}})";
  EXPECT_NO_THROW(LoadCylinderTarget(write("good.json", good)));
  const auto error = [&](const std::string& name, std::string text, const std::string& from, const std::string& to) {
    text.replace(text.find(from), from.size(), to);
    return testing::ErrorOf([&] { LoadCylinderTarget(write(name, text)); });
  };
  EXPECT_NE(error("kind.json", good, "\"cylinder\"", "\"sphere\"").find("kind.json: kind"), std::string::npos);
  EXPECT_NE(error("columns.json", good, "\"columns\": 16", "\"columns\": 15").find("columns.json"), std::string::npos);
  EXPECT_NE(error("typo.json", good, "\"rows\"", "\"rowz\"").find("rowz"), std::string::npos);
  EXPECT_NE(error("format.json", good, "polescan-target", "polescan-rig").find("format_name"), std::string::npos);
  EXPECT_NE(error("neg.json", good, "\"diameter_mm\": 415", "\"diameter_mm\": -4").find("diameter_mm"), std::string::npos);
}

}  // namespace
}  // namespace polescan
