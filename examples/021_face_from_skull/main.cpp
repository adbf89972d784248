// 021_face_from_skull: face from skull (thesis 4.2.3, 6.2) on a SYNTHETIC paired population.
//
//   example_021_face_from_skull [OUT_DIR=out]
//
// Reads build/data/skull_2.9.inr (scripts/fetch-data.sh), extracts the skull at iso 2.9 by
// marching tetrahedra. Only one real skull exists, so a synthetic population of 40 skull/face
// pairs is made: the canonical face (tests/data/canonical_face.obj), scaled and placed in front
// of the skull by a fixed similarity transform, and the skull are deformed by the SAME random
// smooth warp (affine + quadratic polynomial), and the face is additionally pushed along its
// normals by a soft-tissue thickness proportional to a random 'weight' attribute. PCA models of
// faces and (subsampled) skulls, a RidgeMap skull -> face coefficients, and an AttributeFitter
// (linear weight attribute + skull term, eq. 4.27) give the face of a held-out skull and thin/heavy variants.
#include <morphage/core/random.hpp>
#include <morphage/fitting/attribute_fitter.hpp>
#include <morphage/learn/linear_regression.hpp>
#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/marching_tetrahedra.hpp>
#include <morphage/geometry/normals.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/inr.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/model/pca_model.hpp>
#include <morphage/model/ridge_map.hpp>
#include <morphage/render/rasterizer.hpp>

#include <cstdio>
#include <exception>
#include <string>
#include <filesystem>

namespace {
using Mesh = morphage::TriangleMesh<double>;
using Pts = Mesh::Points;

bool exists(const std::string& p) {
  return std::filesystem::exists(p);
}

// Smooth warp x -> x + A (x - c)/s * s + Q * quadratic monomials, coefficients drawn once per sample.
struct Warp {
  Eigen::Matrix3d A;
  Eigen::Matrix<double, 3, 6> Q;
  Eigen::Vector3d c;
  double s;
  Pts apply(const Pts& P) const {
    Pts R(P.rows(), 3);
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      const Eigen::Vector3d u = (P.row(i).transpose() - c) / s;
      Eigen::Matrix<double, 6, 1> m;
      m << u.x() * u.x(), u.y() * u.y(), u.z() * u.z(), u.x() * u.y(), u.y() * u.z(), u.x() * u.z();
      R.row(i) = (c + s * (u + A * u + Q * m)).transpose();
    }
    return R;
  }
};

Eigen::VectorXd flat(const Pts& P) { return Eigen::Map<const Eigen::VectorXd>(P.data(), P.size()); }
Pts unflat(const Eigen::VectorXd& v) { return Eigen::Map<const Pts>(v.data(), v.size() / 3, 3); }

void render(const Mesh& m, const std::string& path, const Eigen::Vector3d& dir) {
  morphage::Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fovY = 25;
  cam = cam.fitToBox(morphage::boundingBox(m), dir, 0.04);
  morphage::RenderOptions o;
  o.supersampling = 2;
  o.background = Eigen::Vector3d(1, 1, 1);
  o.baseColor = Eigen::Vector3d(0.85, 0.78, 0.72);
  const auto r = morphage::renderMesh(m, cam, o);
  morphage::writePNG(path, r.image.view());
}

Mesh sideBySide(const Mesh& a, const Mesh& b) {
  Mesh m;
  const double w = (a.vertices.col(0).maxCoeff() - a.vertices.col(0).minCoeff()) * 1.15;
  m.vertices.resize(a.vertices.rows() + b.vertices.rows(), 3);
  m.vertices.topRows(a.vertices.rows()) = a.vertices;
  m.vertices.bottomRows(b.vertices.rows()) = b.vertices;
  m.vertices.bottomRows(b.vertices.rows()).col(0).array() += w;
  m.faces.resize(a.faces.rows() + b.faces.rows(), 3);
  m.faces.topRows(a.faces.rows()) = a.faces;
  m.faces.bottomRows(b.faces.rows()) = b.faces.array() + Mesh::Index(a.vertices.rows());
  return m;
}
}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string outDir = argc > 1 ? argv[1] : "out";
    const std::string inr = "build/data/skull_2.9.inr", facePath = "tests/data/canonical_face.obj";
    if (!exists(inr)) {
      std::fprintf(stderr, "example_021_face_from_skull: %s not found: run scripts/fetch-data.sh from the repository root\n", inr.c_str());
      return 2;
    }
    std::filesystem::create_directories(outDir);
    const auto vol = morphage::readInr(inr);
    const Mesh skull = morphage::marchingTetrahedra<double>(vol.values, vol.dims, vol.voxelSize, 2.9);
    std::printf("skull: %zux%zux%zu volume, iso 2.9 -> %zu vertices, %zu triangles\n", vol.dims[0], vol.dims[1],
                vol.dims[2], skull.numVertices(), skull.numFaces());
    const Eigen::Vector3d view(0, 1, 0);  // the skull's face looks towards -y in the volume
    render(skull, outDir + "/skull_surface.png", view);

    // Similarity transform of the canonical face (looks towards +z, y up) onto the skull's face
    // region: rotate so +z -> -y and +y -> +z, scale its width to 0.9 of the skull's x extent,
    // and put it in front (min y) of the skull, centred in x and in the upper 60% in z.
    Mesh face = morphage::readMesh<double>(facePath);
    const auto sb = morphage::boundingBox(skull);
    const auto fb0 = morphage::boundingBox(face);
    Eigen::Matrix3d Rm;
    Rm << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    const double scale = 0.9 * (sb.max().x() - sb.min().x()) / (fb0.max().x() - fb0.min().x());
    for (Eigen::Index i = 0; i < face.vertices.rows(); ++i)
      face.vertices.row(i) = (scale * (Rm * (face.vertices.row(i).transpose() - fb0.center()))).transpose();
    const auto fb = morphage::boundingBox(face);
    const Eigen::Vector3d shift(sb.center().x() - fb.center().x(), sb.min().y() - fb.max().y() + 0.55 * (fb.max().y() - fb.min().y()),
                                sb.min().z() + 0.55 * (sb.max().z() - sb.min().z()) - fb.center().z());
    face.vertices.rowwise() += shift.transpose();
    const Pts faceNormals = morphage::vertexNormals(face);

    // Skull landmarks for the model: every k-th vertex (the PCA of ~100k vertices x 40 is not needed).
    const Eigen::Index stride = std::max<Eigen::Index>(1, skull.vertices.rows() / 3000);
    Pts skullSub(skull.vertices.rows() / stride, 3);
    for (Eigen::Index i = 0; i < skullSub.rows(); ++i) skullSub.row(i) = skull.vertices.row(i * stride);

    const int P = 40;
    morphage::Random rng(2026);
    const double s = 0.5 * (sb.max() - sb.min()).norm();
    const double tissue = 0.04 * s;  // soft-tissue offset range (mm) over weight in [-1, 1]
    Eigen::MatrixXd S(P, skullSub.size()), F(P, face.vertices.size());
    Eigen::VectorXd weight(P);
    std::vector<Warp> warps;
    for (int p = 0; p < P; ++p) {
      Warp w;
      w.c = sb.center();
      w.s = s;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) w.A(r, c) = 0.06 * rng.normal();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 6; ++c) w.Q(r, c) = 0.04 * rng.normal();
      weight(p) = 2 * rng.uniform() - 1;
      Pts fp = face.vertices + tissue * weight(p) * faceNormals;
      S.row(p) = flat(w.apply(skullSub)).transpose();
      F.row(p) = flat(w.apply(fp)).transpose();
      warps.push_back(w);
    }
    // Hold out the last pair.
    const int train = P - 1;
    const auto faceModel = morphage::PCAModel<double>::build(F.topRows(train));
    const auto skullModel = morphage::PCAModel<double>::build(S.topRows(train));
    const Eigen::MatrixXd A = skullModel.coefficientsOfRows(S.topRows(train)).transpose();
    const Eigen::MatrixXd B = faceModel.coefficientsOfRows(F.topRows(train)).transpose();
    const auto map = morphage::RidgeMap<double>::fitAuto(A, B);
    const Eigen::VectorXd beta = skullModel.coefficients(S.row(train).transpose());
    const Eigen::VectorXd alpha = map.predict(beta);
    const Pts recon = unflat(faceModel.instance(alpha));
    const Pts truth = unflat(F.row(train).transpose());
    const double err = (recon - truth).rowwise().norm().mean();
    const double errMean = (unflat(faceModel.mean()) - truth).rowwise().norm().mean();
    std::printf("synthetic population: %d skull/face pairs (1 real skull, 1 real face, shared random warps)\n", P);
    std::printf("face model %ld components, skull model %ld, ridge lambda %.3g\n", long(faceModel.numComponents()),
                long(skullModel.numComponents()), map.lambda());
    std::printf("held-out face: mean vertex distance %.3f mm (mean face: %.3f mm; face width %.1f mm)\n", err, errMean,
                fb.max().x() - fb.min().x());

    // Linear weight attribute: least-squares direction d in face-coefficient space, weight ~ d^T alpha + b.
    Eigen::MatrixXd X(train, B.rows() + 1);
    X.leftCols(B.rows()) = B.transpose();
    X.col(B.rows()).setOnes();
    const Eigen::VectorXd g = X.colPivHouseholderQr().solve(weight.head(train));
    const Eigen::VectorXd d = g.head(B.rows());
    // Thin / heavy: AttributeFitter with the linear weight attribute set to -1 / +1 and the skull
    // term lambda_s ||beta - M alpha||^2 (eq. 4.27), M the ridge map face -> skull coefficients.
    const double wHat = d.dot(alpha) + g(B.rows());
    morphage::LinearRegression<double> lin;
    lin.weights = d;
    lin.bias = g(B.rows());
    const auto faceToSkull = morphage::RidgeMap<double>::fitAuto(B, A);
    morphage::AttributeFitter fitter(faceModel.numComponents());
    fitter.addAttribute("weight", lin);
    fitter.setSkullTerm(faceToSkull.matrix(), beta, 1.0);
    fitter.setTarget("weight", -1.0);
    const auto thinFit = fitter.fit(alpha);
    fitter.setTarget("weight", 1.0);
    const auto heavyFit = fitter.fit(alpha);
    const Eigen::VectorXd thin = thinFit.alpha, heavy = heavyFit.alpha;
    std::printf("attribute fits: thin weight %.2f, heavy weight %.2f (skull term weight 1)\n",
                thinFit.attributes.at("weight"), heavyFit.attributes.at("weight"));
    std::printf("held-out weight %.2f, predicted from the reconstruction %.2f; variants at weight -1 (thin) and +1 (heavy)\n",
                weight(train), wHat);

    Mesh rm = face, tm = face;
    rm.vertices = recon;
    tm.vertices = truth;
    const Eigen::Vector3d faceView(0, 1, 0);
    render(sideBySide(rm, tm), outDir + "/face_from_skull.png", faceView);
    rm.vertices = unflat(faceModel.instance(thin));
    render(rm, outDir + "/face_from_skull_thin.png", faceView);
    rm.vertices = unflat(faceModel.instance(heavy));
    render(rm, outDir + "/face_from_skull_heavy.png", faceView);
    std::printf("wrote %s/{skull_surface,face_from_skull,face_from_skull_thin,face_from_skull_heavy}.png\n", outDir.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_021_face_from_skull: %s\n", e.what());
    return 1;
  }
}
