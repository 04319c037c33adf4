// Test-time peer: runs PCL's pcl::people::GroundBasedPeopleDetectionApp (PCL 1.13, Debian libpcl-dev) on frames
// Sunlit writes, with the app's defaults (voxel 0.06 m, person height 1.3-2.3 m, width 0.1-8 m, head distance
// 0.3 m, landscape, head centroid), and prints every cluster with its HOG confidence. Built by
// scripts/setup-pcl-peer.sh into target/pcl-peer/pcl_people; never part of Sunlit's build.
//
// Usage: pcl_people SVM_YAML FRAME...
// Frame file (little-endian): "SLRGBD01", u32 width, u32 height, f64 fx, fy, cx, cy, f64 a, b, c, d (ground:
// a x + b y + c z + d = 0), width*height f32 x, y, z (NaN = no depth), width*height*3 bytes RGB.
// Output per frame: "frame <file> <compute ms> <clusters>", then per cluster
// "person ttop.xyz tbottom.xyz tcenter.xyz confidence height top_v bottom_v image_height".
#include <pcl/people/ground_based_people_detection_app.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

using PointT = pcl::PointXYZRGBA;

namespace {

template <typename T> bool read(std::ifstream &in, T &v) {
  return static_cast<bool>(in.read(reinterpret_cast<char *>(&v), sizeof(T)));
}

bool load(const std::string &path, pcl::PointCloud<PointT>::Ptr &cloud, Eigen::Matrix3f &k, Eigen::VectorXf &ground) {
  std::ifstream in(path, std::ios::binary);
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "SLRGBD01", 8) != 0) {
    std::cerr << path << ": not an SLRGBD01 frame\n";
    return false;
  }
  uint32_t w = 0, h = 0;
  double v[8];
  if (!read(in, w) || !read(in, h) || w == 0 || h == 0 || w > 10000 || h > 10000) {
    std::cerr << path << ": bad size\n";
    return false;
  }
  for (double &x : v) {
    if (!read(in, x)) {
      std::cerr << path << ": truncated header\n";
      return false;
    }
  }
  std::vector<float> xyz(static_cast<size_t>(w) * h * 3);
  std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
  if (!in.read(reinterpret_cast<char *>(xyz.data()), xyz.size() * sizeof(float)) ||
      !in.read(reinterpret_cast<char *>(rgb.data()), rgb.size())) {
    std::cerr << path << ": truncated pixels\n";
    return false;
  }
  cloud.reset(new pcl::PointCloud<PointT>(w, h));
  cloud->is_dense = false;
  for (size_t i = 0; i < static_cast<size_t>(w) * h; ++i) {
    PointT &p = (*cloud)[i];
    p.x = xyz[3 * i];
    p.y = xyz[3 * i + 1];
    p.z = xyz[3 * i + 2];
    p.r = rgb[3 * i];
    p.g = rgb[3 * i + 1];
    p.b = rgb[3 * i + 2];
    p.a = 255;
  }
  k << v[0], 0, v[2], 0, v[1], v[3], 0, 0, 1;
  ground.resize(4);
  ground << v[4], v[5], v[6], v[7];
  return true;
}

} // namespace

int main(int argc, char **argv) {
  if (argc < 3) {
    std::cerr << "usage: pcl_people SVM_YAML FRAME...\n";
    return 2;
  }
  pcl::people::PersonClassifier<pcl::RGB> classifier;
  if (!classifier.loadSVMFromFile(argv[1])) {
    std::cerr << argv[1] << ": cannot load the SVM\n";
    return 2;
  }
  for (int a = 2; a < argc; ++a) {
    pcl::PointCloud<PointT>::Ptr cloud;
    Eigen::Matrix3f k;
    Eigen::VectorXf ground;
    if (!load(argv[a], cloud, k, ground))
      return 1;
    // The sample app's settings (people/apps/main_ground_based_people_detection.cpp).
    pcl::people::GroundBasedPeopleDetectionApp<PointT> det;
    det.setVoxelSize(0.06f);
    det.setIntrinsics(k);
    det.setClassifier(classifier);
    det.setPersonClusterLimits(1.3f, 2.3f, 0.1f, 8.0f);
    det.setInputCloud(cloud);
    det.setGround(ground);
    std::vector<pcl::people::PersonCluster<PointT>> clusters;
    auto t0 = std::chrono::steady_clock::now();
    bool ok = det.compute(clusters);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!ok)
      clusters.clear();
    std::printf("frame %s %.3f %zu\n", argv[a], ms, clusters.size());
    for (auto &c : clusters) {
      Eigen::Vector3f t = c.getTTop(), b = c.getTBottom(), m = c.getTCenter();
      float tv = k(1, 1) * t.y() / t.z() + k(1, 2);
      float bv = k(1, 1) * b.y() / b.z() + k(1, 2);
      std::printf("person %f %f %f %f %f %f %f %f %f %f %f %f %f %u\n", t.x(), t.y(), t.z(), b.x(), b.y(), b.z(), m.x(),
                  m.y(), m.z(), c.getPersonConfidence(), c.getHeight(), tv, bv, cloud->height);
    }
  }
  return 0;
}
