// libFuzzer target: the model directories' metadata. The input, split at its first "\n---\n", is
// written as the model.json of a PCA model directory and the meta.json of a wrinkle model
// directory (the part before) and as its count_model.json (the part after); the arrays are
// valid. Both loaders must throw morphage::Error or load a consistent model.
#include <morphage/io/npy.hpp>
#include <morphage/model/io/pca_model_dir.hpp>
#include <morphage/wrinkle/io/wrinkle_model_io.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

std::string fuzzRoot() {
  static const std::string root = [] {
    const std::string r = std::filesystem::temp_directory_path().string() + "/morphage_fuzz_dirs_" + std::to_string(::getpid());
    std::filesystem::create_directories(r + "/pca");
    std::filesystem::create_directories(r + "/wrinkle");
    const Eigen::MatrixXd basis = Eigen::MatrixXd::Identity(6, 2);
    morphage::savePCAModelDir(r + "/pca", morphage::PCAModel<double>(Eigen::VectorXd::Zero(6), basis, Eigen::Vector2d(2, 1)));
    const std::vector<float> occ(8 * 8 * 4, 0.5f), grid(8 * 8, 1.0f);
    morphage::writeNpy(r + "/wrinkle/occurrence.npy", occ.data(), {8, 8, 4});
    morphage::writeNpy(r + "/wrinkle/distance.npy", grid.data(), {8, 8});
    morphage::writeNpy(r + "/wrinkle/length.npy", grid.data(), {8, 8});
    return r;
  }();
  return root;
}

void put(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = input.find("\n---\n");
  const std::string text = input.substr(0, cut), count = cut == std::string::npos ? std::string() : input.substr(cut + 5);
  const std::string r = fuzzRoot();
  put(r + "/pca/model.json", text);
  try {
    const auto m = morphage::loadPCAModelDir(r + "/pca");
    if (m.dimension() != 6 || m.numComponents() != 2) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  put(r + "/wrinkle/meta.json", text);
  put(r + "/wrinkle/count_model.json", count);
  try {
    const auto w = morphage::loadWrinkleModel(r + "/wrinkle");
    if (w.maps.width != 8 || w.maps.height != 8) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  return 0;
}
