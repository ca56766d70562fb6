// Supervoxels + LCCP (PCL) on frames given by the rgbd-rbf clutter benchmark.
//
// Reads lines "IN OUT" on stdin. IN: int32 n, then n × (float32 x, y, z, uint32 rgba) — the
// frame's usable points (finite, off every support plane), in pixel order. OUT: n int32
// labels (0 = none). Prints "IN ms" per frame: the time of supervoxels + LCCP only, one core.
// Parameters on the command line, in the order of PCL's example_lccp_segmentation:
//   voxel seed color spatial normal concavity smoothness min_segment k_factor sanity
#include <chrono>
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

int main(int argc, char **argv) {
  if (argc != 11) {
    std::cerr << "usage: lccp_harness voxel seed color spatial normal concavity smoothness "
                 "min_segment k_factor sanity < pairs\n";
    return 2;
  }
  const float voxel = std::stof(argv[1]), seed = std::stof(argv[2]);
  const float color = std::stof(argv[3]), spatial = std::stof(argv[4]);
  const float normal = std::stof(argv[5]), concavity = std::stof(argv[6]);
  const float smoothness = std::stof(argv[7]);
  const unsigned min_segment = std::stoul(argv[8]), k_factor = std::stoul(argv[9]);
  const bool sanity = std::stoi(argv[10]) != 0;
  std::string in_path, out_path;
  while (std::cin >> in_path >> out_path) {
    pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
    if (!read_points(in_path, *cloud)) {
      std::cerr << in_path << ": cannot read\n";
      return 1;
    }
    auto t0 = std::chrono::steady_clock::now();
    pcl::SupervoxelClustering<PointT> super(voxel, seed);
    super.setUseSingleCameraTransform(true);  // a Kinect-class camera, as PCL's example
    super.setInputCloud(cloud);
    super.setColorImportance(color);
    super.setSpatialImportance(spatial);
    super.setNormalImportance(normal);
    std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> clusters;
    super.extract(clusters);
    std::multimap<std::uint32_t, std::uint32_t> adjacency;
    super.getSupervoxelAdjacency(adjacency);
    pcl::LCCPSegmentation<PointT> lccp;
    lccp.setConcavityToleranceThreshold(concavity);
    lccp.setSanityCheck(sanity);
    lccp.setSmoothnessCheck(true, voxel, seed, smoothness);
    lccp.setKFactor(k_factor);
    lccp.setInputSupervoxels(clusters, adjacency);
    lccp.setMinSegmentSize(min_segment);
    lccp.segment();
    pcl::PointCloud<pcl::PointXYZL>::Ptr labeled = super.getLabeledCloud();
    lccp.relabelCloud(*labeled);
    auto t1 = std::chrono::steady_clock::now();
    std::vector<int32_t> labels(cloud->size(), 0);
    // getLabeledCloud keeps the input order (one point per input point)
    for (std::size_t i = 0; i < labeled->size() && i < labels.size(); ++i)
      labels[i] = static_cast<int32_t>((*labeled)[i].label);
    std::ofstream out(out_path, std::ios::binary);
    out.write(reinterpret_cast<const char *>(labels.data()), labels.size() * 4);
    double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    std::printf("%s %.3f %zu\n", in_path.c_str(), ms, labeled->size());
    std::fflush(stdout);
  }
  return 0;
}
