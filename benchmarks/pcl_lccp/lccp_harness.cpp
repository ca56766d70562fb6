// Supervoxels + LCCP (PCL) on frames given by the rgbd-rbf clutter benchmark.
//
// Reads lines "IN OUT" on stdin. IN: int32 n, then n × (float32 x, y, z, uint32 rgba) — the
// frame's usable points (finite, off every support plane), in pixel order. OUT: n int32
// labels (0 = none). Prints "IN wall_ms n cpu_ms" per frame: the time of PCL's segmentation
// only — supervoxels (voxel cloud, normals, seeds, clustering, adjacency) + LCCP + relabelling,
// from the points in memory (reading and writing the files are outside the clocks) — as the
// minimum over `repeats` runs, in wall-clock and in process CPU time (all threads).
// Parameters on the command line, in the order of PCL's example_lccp_segmentation:
//   voxel seed color spatial normal concavity smoothness min_segment k_factor sanity [repeats]
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

using PointT = pcl::PointXYZRGBA;

static bool read_points(const std::string &path, pcl::PointCloud<PointT> &cloud) {
  std::ifstream in(path, std::ios::binary);
  int32_t n = 0;
  if (!in.read(reinterpret_cast<char *>(&n), 4) || n < 0) return false;
  cloud.resize(n);
  for (int32_t i = 0; i < n; ++i) {
    float xyz[3];
    uint32_t rgba;
    in.read(reinterpret_cast<char *>(xyz), 12);
    in.read(reinterpret_cast<char *>(&rgba), 4);
    PointT &p = cloud[i];
    p.x = xyz[0];
    p.y = xyz[1];
    p.z = xyz[2];
    p.rgba = rgba;
  }
  cloud.width = n;
  cloud.height = 1;
  cloud.is_dense = true;
  return static_cast<bool>(in);
}

static double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

struct Params {
  float voxel, seed, color, spatial, normal, concavity, smoothness;
  unsigned min_segment, k_factor;
  bool sanity;
};

// Supervoxels + LCCP on one cloud: the labelled cloud (one point per input point, in order).
static pcl::PointCloud<pcl::PointXYZL>::Ptr segment(const pcl::PointCloud<PointT>::Ptr &cloud,
                                                    const Params &p) {
  pcl::SupervoxelClustering<PointT> super(p.voxel, p.seed);
  super.setUseSingleCameraTransform(true);  // a Kinect-class camera, as PCL's example
  super.setInputCloud(cloud);
  super.setColorImportance(p.color);
  super.setSpatialImportance(p.spatial);
  super.setNormalImportance(p.normal);
  std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> clusters;
  super.extract(clusters);
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  super.getSupervoxelAdjacency(adjacency);
  pcl::LCCPSegmentation<PointT> lccp;
  lccp.setConcavityToleranceThreshold(p.concavity);
  lccp.setSanityCheck(p.sanity);
  lccp.setSmoothnessCheck(true, p.voxel, p.seed, p.smoothness);
  lccp.setKFactor(p.k_factor);
  lccp.setInputSupervoxels(clusters, adjacency);
  lccp.setMinSegmentSize(p.min_segment);
  lccp.segment();
  pcl::PointCloud<pcl::PointXYZL>::Ptr labeled = super.getLabeledCloud();
  lccp.relabelCloud(*labeled);
  return labeled;
}

int main(int argc, char **argv) {
  if (argc != 11 && argc != 12) {
    std::cerr << "usage: lccp_harness voxel seed color spatial normal concavity smoothness "
                 "min_segment k_factor sanity [repeats] < pairs\n";
    return 2;
  }
  const Params p{std::stof(argv[1]),       std::stof(argv[2]),       std::stof(argv[3]),
                 std::stof(argv[4]),       std::stof(argv[5]),       std::stof(argv[6]),
                 std::stof(argv[7]),       static_cast<unsigned>(std::stoul(argv[8])),
                 static_cast<unsigned>(std::stoul(argv[9])), std::stoi(argv[10]) != 0};
  const int repeats = argc == 12 ? std::max(1, std::stoi(argv[11])) : 1;
  std::string in_path, out_path;
  while (std::cin >> in_path >> out_path) {
    pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
    if (!read_points(in_path, *cloud)) {
      std::cerr << in_path << ": cannot read\n";
      return 1;
    }
    double wall = 1e300, cpu = 1e300;
    pcl::PointCloud<pcl::PointXYZL>::Ptr labeled;
    for (int k = 0; k < repeats; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = cpu_ms();
      labeled = segment(cloud, p);
      const double c1 = cpu_ms();
      const auto t1 = std::chrono::steady_clock::now();
      wall = std::min(wall, std::chrono::duration<double, std::milli>(t1 - t0).count());
      cpu = std::min(cpu, c1 - c0);
    }
    std::vector<int32_t> labels(cloud->size(), 0);
    // getLabeledCloud keeps the input order (one point per input point)
    for (std::size_t i = 0; i < labeled->size() && i < labels.size(); ++i)
      labels[i] = static_cast<int32_t>((*labeled)[i].label);
    std::ofstream out(out_path, std::ios::binary);
    out.write(reinterpret_cast<const char *>(labels.data()), labels.size() * 4);
    std::printf("%s %.3f %zu %.3f\n", in_path.c_str(), wall, labeled->size(), cpu);
    std::fflush(stdout);
  }
  return 0;
}
