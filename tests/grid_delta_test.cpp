// Grid increments: what the base station decodes is the robot's grid, bit for bit, whether the
// grid changed in place, grew, moved or was replaced; a wrong base or a corrupt packet is an
// InputError, never a silently wrong grid.
#include "multilevel_mapping/common/grid_delta.hpp"

#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <random>

namespace {

using mlm::link::decodeGrid;
using mlm::link::encodeGrid;
using mlm::link::GridImage;
using mlm::link::gridPacketNeedsBase;
using mlm::test::has;
using mlm::test::inputErrorOf;

GridImage blankGrid(int width, int height, const mlm::Pose2& origin) {
  GridImage grid;
  grid.level = 1;
  grid.level_height_m = 2.5;
  grid.resolution_m = 0.05;
  grid.width = width;
  grid.height = height;
  grid.origin = origin;
  grid.cells.assign(static_cast<std::size_t>(width) * height, -1);
  return grid;
}

// Marks a few free/occupied patches, as scans do.
void scribble(GridImage& grid, std::mt19937& rng, int patches) {
  std::uniform_int_distribution<int> col(0, grid.width - 10), row(0, grid.height - 10);
  for (int p = 0; p < patches; ++p) {
    const int c0 = col(rng);
    const int r0 = row(rng);
    const std::int8_t value = p % 3 == 0 ? 100 : 0;
    for (int r = r0; r < r0 + 6; ++r) {
      for (int c = c0; c < c0 + 6; ++c) grid.cells[static_cast<std::size_t>(r) * grid.width + c] = value;
    }
  }
}

// `grid` grown by `left`, `bottom`, `right`, `top` unknown cells; the origin moves with it.
GridImage grown(const GridImage& grid, int left, int bottom, int right, int top) {
  const mlm::Pose2 origin =
      grid.origin * mlm::makePose2(-left * grid.resolution_m, -bottom * grid.resolution_m, 0.0);
  GridImage out = blankGrid(grid.width + left + right, grid.height + bottom + top, origin);
  out.level = grid.level;
  out.level_height_m = grid.level_height_m;
  for (int r = 0; r < grid.height; ++r) {
    for (int c = 0; c < grid.width; ++c) {
      out.cells[static_cast<std::size_t>(r + bottom) * out.width + c + left] =
          grid.cells[static_cast<std::size_t>(r) * grid.width + c];
    }
  }
  return out;
}

TEST(GridDelta, AWholeGridRoundTripsBitForBit) {
  std::mt19937 rng(3);
  GridImage grid = blankGrid(200, 150, mlm::makePose2(-3.2, 7.5, 0.3));
  scribble(grid, rng, 40);
  const auto packet = encodeGrid(nullptr, grid);
  EXPECT_FALSE(gridPacketNeedsBase(packet, "test"));
  EXPECT_EQ(decodeGrid(nullptr, packet, "test"), grid);
  // Mostly unknown cells compress far below one byte per cell.
  EXPECT_LT(packet.size(), grid.cells.size() / 4);
}

TEST(GridDelta, AnIncrementCarriesOnlyTheChangedCells) {
  std::mt19937 rng(4);
  GridImage before = blankGrid(400, 400, mlm::makePose2(1.0, 2.0, -0.7));
  scribble(before, rng, 300);
  GridImage after = before;
  scribble(after, rng, 5);
  const auto full = encodeGrid(nullptr, after);
  const auto delta = encodeGrid(&before, after);
  EXPECT_TRUE(gridPacketNeedsBase(delta, "test"));
  EXPECT_EQ(decodeGrid(&before, delta, "test"), after);
  EXPECT_LT(delta.size() * 5, full.size()) << "delta " << delta.size() << " B, full " << full.size();
}

TEST(GridDelta, AnUnchangedGridCostsAHeaderOnly) {
  std::mt19937 rng(5);
  GridImage grid = blankGrid(300, 300, mlm::Pose2::Identity());
  scribble(grid, rng, 100);
  const auto delta = encodeGrid(&grid, grid);
  EXPECT_LT(delta.size(), 100u);
  EXPECT_EQ(decodeGrid(&grid, delta, "test"), grid);
}

TEST(GridDelta, AGrownGridIsAnIncrementOnItsOldCells) {
  std::mt19937 rng(6);
  GridImage before = blankGrid(120, 80, mlm::makePose2(0.4, -1.1, 1.2));
  scribble(before, rng, 60);
  GridImage after = grown(before, 64, 0, 0, 64);
  scribble(after, rng, 3);
  const auto delta = encodeGrid(&before, after);
  EXPECT_TRUE(gridPacketNeedsBase(delta, "test"));
  EXPECT_EQ(decodeGrid(&before, delta, "test"), after);
  EXPECT_LT(delta.size() * 3, encodeGrid(nullptr, after).size());
}

TEST(GridDelta, AGridOffTheOldLatticeIsSentWhole) {
  std::mt19937 rng(7);
  GridImage before = blankGrid(100, 100, mlm::Pose2::Identity());
  scribble(before, rng, 30);
  GridImage moved = before;
  moved.origin = mlm::makePose2(0.012, 0.0, 0.0);  // a quarter cell: no common lattice
  GridImage coarser = before;
  coarser.resolution_m = 0.1;
  for (const GridImage* after : {&moved, &coarser}) {
    const auto packet = encodeGrid(&before, *after);
    EXPECT_FALSE(gridPacketNeedsBase(packet, "test"));
    EXPECT_EQ(decodeGrid(nullptr, packet, "test"), *after);
  }
}

TEST(GridDelta, AWrongOrMissingBaseIsAnError) {
  std::mt19937 rng(8);
  GridImage before = blankGrid(100, 100, mlm::Pose2::Identity());
  scribble(before, rng, 30);
  GridImage after = before;
  scribble(after, rng, 2);
  const auto delta = encodeGrid(&before, after);
  EXPECT_TRUE(has(inputErrorOf([&] { decodeGrid(nullptr, delta, "grid/1 #7"); }),
                  "grid/1 #7: byte"));
  EXPECT_TRUE(has(inputErrorOf([&] { decodeGrid(nullptr, delta, "grid/1 #7"); }),
                  "needs the grid it was made against"));
  GridImage other = before;
  other.cells[17] = 100;  // same size, one cell different: the checksum tells
  EXPECT_TRUE(has(inputErrorOf([&] { decodeGrid(&other, delta, "g"); }), "another grid"));
  const GridImage smaller = blankGrid(50, 50, mlm::Pose2::Identity());
  EXPECT_TRUE(has(inputErrorOf([&] { decodeGrid(&smaller, delta, "g"); }), "another grid"));
}

TEST(GridDelta, CorruptOrTruncatedPacketsAreErrors) {
  std::mt19937 rng(9);
  GridImage grid = blankGrid(64, 64, mlm::Pose2::Identity());
  scribble(grid, rng, 20);
  const auto packet = encodeGrid(nullptr, grid);
  EXPECT_TRUE(has(inputErrorOf([&] { decodeGrid(nullptr, {}, "p"); }), "p: not an encoded grid"));
  auto truncated = packet;
  truncated.resize(packet.size() / 2);
  EXPECT_TRUE(has(inputErrorOf([&] { decodeGrid(nullptr, truncated, "p"); }), "corrupt or truncated"));
  // Every single flipped byte after the header is caught by zlib's checksum or the checks.
  for (std::size_t i = 8; i < packet.size(); ++i) {
    auto flipped = packet;
    flipped[i] ^= 0x5a;
    EXPECT_NE(inputErrorOf([&] { decodeGrid(nullptr, flipped, "p"); }), "<no InputError thrown>")
        << "byte " << i;
  }
  // A length field claiming more than any grid is refused before allocating.
  auto huge = packet;
  huge[7] = 0x7f;
  EXPECT_TRUE(has(inputErrorOf([&] { decodeGrid(nullptr, huge, "p"); }), "more than any grid"));
}

TEST(GridDelta, CellsMustHoldTheGridSize) {
  GridImage grid = blankGrid(10, 10, mlm::Pose2::Identity());
  grid.cells.pop_back();
  EXPECT_THROW(encodeGrid(nullptr, grid), std::invalid_argument);
}

}  // namespace
