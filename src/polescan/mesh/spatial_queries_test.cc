// The cell map, the point grid and the closest-point grid against brute force
// on random points and triangles (fixed seeds).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "polescan/mesh/cell_map.h"
#include "polescan/mesh/closest_point.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

std::vector<Eigen::Vector3f> RandomPoints(std::mt19937_64* random, int count, double extent) {
  std::uniform_real_distribution<double> uniform(-extent, extent);
  std::vector<Eigen::Vector3f> points(static_cast<std::size_t>(count));
  for (auto& p : points) p = Eigen::Vector3f(float(uniform(*random)), float(uniform(*random)), float(uniform(*random)));
  return points;
}

// The nearest of the points to q by looking at every one: its index and
// distance (the first of equals, as the grid breaks ties).
struct Brute {
  int index = -1;
  double distance = 0;
};

Brute BruteNearest(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& q) {
  float best = std::numeric_limits<float>::infinity();
  int best_index = -1;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float d = (points[i] - q).squaredNorm();
    if (d < best) best = d, best_index = int(i);
  }
  return {best_index, std::sqrt(double(best))};
}

TEST(CellMap, PacksMonotonicallyAndFindsWhatWasInserted) {
  EXPECT_LT(PackCell(-1, 5, 5), PackCell(0, -5, -5));
  EXPECT_LT(PackCell(3, -1, 9), PackCell(3, 0, -9));
  EXPECT_LT(PackCell(3, 4, -1), PackCell(3, 4, 0));
  const CellIndex back = UnpackCell(PackCell(-1000000, 17, 1000000));
  EXPECT_EQ(back.i, -1000000);
  EXPECT_EQ(back.j, 17);
  EXPECT_EQ(back.k, 1000000);
  EXPECT_THROW(PackCell(1 << 20, 0, 0), InputError);

  std::mt19937_64 random(7);
  std::uniform_int_distribution<int> coordinate(-3000, 3000);
  CellMap map(4);  // grows many times
  std::map<std::uint64_t, std::int32_t> truth;
  for (int n = 0; n < 20000; ++n) {
    const std::uint64_t key = PackCell(coordinate(random), coordinate(random), coordinate(random));
    const auto [value, inserted] = map.Insert(key, n);
    const auto [it, truly_inserted] = truth.insert({key, n});
    EXPECT_EQ(inserted, truly_inserted);
    EXPECT_EQ(value, it->second);
  }
  EXPECT_EQ(map.size(), truth.size());
  for (const auto& [key, value] : truth) EXPECT_EQ(map.Find(key), value);
  EXPECT_EQ(map.Find(PackCell(5000, 5000, 5000)), -1);
}

TEST(PointGrid, ForEachNearVisitsEveryPointWithinTheRadiusInCellThenIndexOrder) {
  std::mt19937_64 random(11);
  const std::vector<Eigen::Vector3f> points = RandomPoints(&random, 4000, 60.0);
  const std::vector<Eigen::Vector3f> queries = RandomPoints(&random, 300, 70.0);
  for (const double cell : {2.0, 5.0, 7.5}) {
    const PointGrid grid(points, cell);
    for (const double radius : {cell, 2.5 * cell}) {
      for (const Eigen::Vector3f& q : queries) {
        std::vector<int> visited;
        grid.ForEachNear(q, radius, [&](int i) { visited.push_back(i); });
        std::vector<int> within_visited, within;
        for (int i : visited) {
          if ((points[std::size_t(i)] - q).norm() <= radius) within_visited.push_back(i);
        }
        for (int i = 0; i < int(points.size()); ++i) {
          if ((points[std::size_t(i)] - q).norm() <= radius) within.push_back(i);
        }
        std::sort(within_visited.begin(), within_visited.end());
        EXPECT_EQ(within_visited, within);
        // Visit order: by cell (z, then y, then x), ascending index inside a cell.
        for (std::size_t n = 1; n < visited.size(); ++n) {
          const Eigen::Vector3i a = grid.Cell(points[std::size_t(visited[n - 1])].cast<double>());
          const Eigen::Vector3i b = grid.Cell(points[std::size_t(visited[n])].cast<double>());
          const auto order = [](const Eigen::Vector3i& c) { return std::make_tuple(c.z(), c.y(), c.x()); };
          ASSERT_TRUE(order(a) < order(b) || (a == b && visited[n - 1] < visited[n]));
        }
      }
    }
  }
}

TEST(PointGrid, AnIndexSubsetHoldsOnlyThosePoints) {
  std::mt19937_64 random(13);
  const std::vector<Eigen::Vector3f> points = RandomPoints(&random, 2000, 40.0);
  std::vector<int> odd;
  for (int i = 1; i < int(points.size()); i += 2) odd.push_back(i);
  const PointGrid grid(points, odd, 4.0);
  for (const Eigen::Vector3f& q : RandomPoints(&random, 200, 45.0)) {
    std::vector<int> within;
    grid.ForEachNear(q, 6.0, [&](int i) {
      EXPECT_EQ(i % 2, 1);
      if ((points[std::size_t(i)] - q).norm() <= 6.0) within.push_back(i);
    });
    int count = 0;
    for (int i : odd) count += (points[std::size_t(i)] - q).norm() <= 6.0;
    EXPECT_EQ(int(within.size()), count);
  }
}

TEST(PointGrid, NearestAndNearestDistanceMatchBruteForce) {
  std::mt19937_64 random(23);
  const std::vector<Eigen::Vector3f> points = RandomPoints(&random, 2000, 50.0);
  const PointGrid grid(points, 3.0);
  int found_count = 0;
  for (const Eigen::Vector3f& qf : RandomPoints(&random, 400, 90.0)) {
    const Eigen::Vector3d q = qf.cast<double>();
    const Brute brute = BruteNearest(points, qf);
    for (const double reach : {1.0, 2.0, 5.0, 9.0, 40.0, 200.0}) {
      double distance = -1;
      const int index = grid.Nearest(q, reach, &distance);
      // NearestDistance visits every cell within reach: it serves reaches of a few cells.
      const double found = reach < 10 ? grid.NearestDistance(q, reach) : distance;
      if (brute.distance <= reach) {
        ++found_count;
        EXPECT_EQ(index, brute.index);
        EXPECT_EQ(distance, brute.distance);
        EXPECT_EQ(found, brute.distance);
      } else {
        EXPECT_EQ(index, -1);
        EXPECT_TRUE(reach >= 10 || std::isinf(found));
      }
    }
  }
  EXPECT_GT(found_count, 700);
}

TEST(ClosestPointGrid, MatchesBruteForceOnRandomTriangles) {
  std::mt19937_64 random(19);
  std::uniform_real_distribution<double> uniform(-80, 80), offset(-12, 12);
  TriangleMesh mesh;
  for (int f = 0; f < 600; ++f) {
    const Eigen::Vector3d centre(uniform(random), uniform(random), uniform(random));
    for (int k = 0; k < 3; ++k) mesh.vertices.push_back(centre + Eigen::Vector3d(offset(random), offset(random), offset(random)));
    mesh.faces.push_back({3 * f, 3 * f + 1, 3 * f + 2});
  }
  // A face listed twice: equally close, the lower index must win.
  mesh.faces.push_back(mesh.faces[5]);
  for (const double cell : {3.0, 10.0, 25.0}) {
    const ClosestPointGrid grid(mesh, cell);
    for (int n = 0; n < 400; ++n) {
      const Eigen::Vector3d p(uniform(random), uniform(random), uniform(random));
      double brute = std::numeric_limits<double>::infinity();
      int brute_face = -1;
      for (int f = 0; f < mesh.num_faces(); ++f) {
        const auto& t = mesh.faces[std::size_t(f)];
        const double d = (ClosestPointOnTriangle(p, mesh.vertices[std::size_t(t[0])], mesh.vertices[std::size_t(t[1])],
                                                 mesh.vertices[std::size_t(t[2])]) - p).norm();
        if (d < brute) {
          brute = d;
          brute_face = f;
        }
      }
      for (const double max_distance : {5.0, 20.0}) {
        MeshPoint m;
        const bool found = grid.Closest(p, max_distance, &m);
        EXPECT_EQ(found, brute < max_distance);
        EXPECT_EQ(grid.Distance(p, max_distance), found ? brute : max_distance);
        if (found) {
          EXPECT_EQ(m.distance, brute);
          EXPECT_EQ(m.face, brute_face);
          EXPECT_NEAR((m.point - p).norm(), m.distance, 1e-12);
        }
      }
    }
  }
}

}  // namespace
}  // namespace polescan
