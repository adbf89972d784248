// 001_render_mesh: load a mesh and render it with the small z-buffer rasterizer.
//
//   example_001_render_mesh [OUT_DIR=out] [MESH=tests/data/canonical_face.obj]
//
// Writes OUT_DIR/render_mesh.png (Lambert-shaded, or textured when the mesh names a texture),
// OUT_DIR/render_mesh_normals.png (colored by the vertex normals) and
// OUT_DIR/render_mesh_distance.png (distance to the mesh's topmost vertex through viridis, the
// kind of picture registration uses to show errors), OUT_DIR/render_mesh_boundary.png (edge hops
// to the nearest boundary vertex: adjacency + boundary) and OUT_DIR/render_mesh_shadows.png
// (the visibility buffers plus BVH shadow rays towards a low side light). The camera frames the
// mesh's bounding box looking down -z (the canonical face looks towards +z).
#include <morphage/geometry/adjacency.hpp>
#include <morphage/geometry/boundary.hpp>
#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/bvh.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/render/rasterizer.hpp>

#include <cstdio>
#include <deque>
#include <exception>
#include <string>
#include <filesystem>

namespace {
bool exists(const std::string& p) {
  return std::filesystem::exists(p);
}
std::string dirOf(const std::string& p) {
  const auto s = p.find_last_of('/');
  return s == std::string::npos ? std::string(".") : p.substr(0, s);
}
}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string outDir = argc > 1 ? argv[1] : "out";
    const std::string meshPath = argc > 2 ? argv[2] : "tests/data/canonical_face.obj";
    if (!exists(meshPath)) {
      std::fprintf(stderr, "example_001_render_mesh: %s not found (run from the repository root or pass MESH)\n",
                   meshPath.c_str());
      return 1;
    }
    std::filesystem::create_directories(outDir);
    const auto mesh = morphage::readMesh<double>(meshPath);
    std::printf("%s: %zu vertices, %zu triangles\n", meshPath.c_str(), mesh.numVertices(), mesh.numFaces());

    morphage::Camera camera;
    camera.width = 512;
    camera.height = 512;
    camera.fovY = 25;
    // A slightly turned view (from the front-right, a little above) shows the relief.
    camera = camera.fitToBox(morphage::boundingBox(mesh), Eigen::Vector3d(-0.35, -0.2, -1.0), 0.04);

    morphage::RenderOptions options;
    options.supersampling = 3;
    options.background = Eigen::Vector3d(1, 1, 1);
    options.baseColor = Eigen::Vector3d(0.85, 0.78, 0.72);

    // Texture named by the mesh file (OBJ map_Kd), relative to the mesh's folder.
    morphage::Image<std::uint8_t> texture;
    if (!mesh.textureFile.empty() && mesh.hasUVs()) {
      const std::string t = mesh.textureFile[0] == '/' ? mesh.textureFile : dirOf(meshPath) + "/" + mesh.textureFile;
      if (exists(t)) texture = morphage::readImage(t);
    }
    const morphage::MeshAppearance appearance =
        morphage::appearanceOf(mesh, texture.empty() ? morphage::ImageView<const std::uint8_t>() : texture.view());

    const morphage::Rasterizer shaded(camera, options);
    const auto r = shaded.render(mesh, appearance);
    morphage::writePNG(outDir + "/render_mesh.png", r.image.view());

    morphage::RenderOptions normalOptions = options;
    normalOptions.colorSource = morphage::ColorSource::Normals;
    const auto n = morphage::renderMesh(mesh, camera, normalOptions);
    morphage::writePNG(outDir + "/render_mesh_normals.png", n.image.view());

    // Euclidean distance of every vertex to the topmost one, as a per-vertex scalar field.
    Eigen::Index top = 0;
    mesh.vertices.col(1).maxCoeff(&top);
    const Eigen::VectorXd dist = (mesh.vertices.rowwise() - mesh.vertices.row(top)).rowwise().norm();
    const auto d = shaded.renderScalarField(mesh, dist);
    morphage::writePNG(outDir + "/render_mesh_distance.png", d.image.view());

    // Hops to the boundary: breadth-first search over the vertex adjacency from all boundary
    // vertices (a closed mesh has none: everything stays at 0).
    const auto adjacency = morphage::vertexAdjacency(mesh);
    const auto onBoundary = morphage::boundaryVertices(mesh);
    Eigen::VectorXd hops = Eigen::VectorXd::Constant(Eigen::Index(mesh.numVertices()), -1);
    std::deque<Eigen::Index> queue;
    for (Eigen::Index i = 0; i < hops.size(); ++i)
      if (onBoundary(i)) {
        hops(i) = 0;
        queue.push_back(i);
      }
    while (!queue.empty()) {
      const Eigen::Index v = queue.front();
      queue.pop_front();
      for (const std::int32_t w : adjacency.row(v))
        if (hops(w) < 0) {
          hops(w) = hops(v) + 1;
          queue.push_back(w);
        }
    }
    hops = hops.cwiseMax(0.0);
    const auto b = shaded.renderScalarField(mesh, hops);
    morphage::writePNG(outDir + "/render_mesh_boundary.png", b.image.view());

    // Cast shadows: a low light from the upper left; each visible surface point (face id and
    // barycentrics of the pixel) sends a shadow ray through the BVH.
    morphage::RenderOptions lightOptions = options;
    lightOptions.lightInCameraFrame = false;
    lightOptions.lightDirection = Eigen::Vector3d(-0.6, 0.45, 0.65).normalized();
    lightOptions.supersampling = 1;
    auto s = morphage::renderMesh(mesh, camera, lightOptions, appearance);
    morphage::RenderOptions ambientOptions = lightOptions;
    ambientOptions.diffuse = 0;
    ambientOptions.visibilityBuffers = false;
    const auto ambientOnly = morphage::renderMesh(mesh, camera, ambientOptions, appearance);
    const morphage::BVH<double> bvh(mesh);
    const double eps = 1e-4 * morphage::boundingBoxDiagonal(mesh);
    for (std::size_t y = 0; y < s.image.height(); ++y)
      for (std::size_t x = 0; x < s.image.width(); ++x) {
        const std::int32_t f = s.faceId(x, y);
        if (f < 0) continue;
        const double w1 = s.barycentric(x, y, 0), w2 = s.barycentric(x, y, 1);
        const Eigen::Vector3d p = (1 - w1 - w2) * mesh.vertices.row(mesh.faces(f, 0)).transpose() +
                                  w1 * mesh.vertices.row(mesh.faces(f, 1)).transpose() +
                                  w2 * mesh.vertices.row(mesh.faces(f, 2)).transpose();
        morphage::Ray<double> ray;
        ray.origin = p;
        ray.direction = lightOptions.lightDirection;
        ray.tMin = eps;
        if (bvh.occluded(ray))  // in shadow only the ambient term remains
          for (std::size_t c = 0; c < 3; ++c) s.image(x, y, c) = ambientOnly.image(x, y, c);
      }
    morphage::writePNG(outDir + "/render_mesh_shadows.png", s.image.view());

    std::printf("wrote %s/render_mesh{,_normals,_distance,_boundary,_shadows}.png (%zu pixels covered)\n",
                outDir.c_str(), r.coveredPixels());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_001_render_mesh: %s\n", e.what());
    return 1;
  }
}
