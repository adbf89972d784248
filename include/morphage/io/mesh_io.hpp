/// \file mesh_io.hpp
/// `readMesh` / `writeMesh`: one entry point for OBJ, PLY and OFF, chosen by the file's
/// extension (case-insensitive). Readers return `TriangleMesh<Scalar>` (double by default).
#pragma once

#include <string>
#include <string_view>

#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/core/atomic_file.hpp"
#include "morphage/io/detail/text_scan.hpp"
#include "morphage/io/obj.hpp"
#include "morphage/io/off.hpp"
#include "morphage/io/ply.hpp"

namespace morphage {

/// Mesh file formats readMesh/writeMesh know.
enum class MeshFormat { OBJ, PLY, OFF };

/// Options of writeMesh (format-specific ones apply only to their format).
struct MeshWriteOptions {
  PlyFormat plyFormat = PlyFormat::BinaryLittleEndian;  ///< PLY body encoding
  bool writeUVs = true;
  bool writeNormals = true;
  bool writeColors = true;
};

/// The format an extension names (".obj", ".ply", ".off"); throws InvalidArgument otherwise.
inline MeshFormat meshFormatFromPath(const std::string& path) {
  const std::string ext = detail::extension(path);
  if (ext == ".obj") return MeshFormat::OBJ;
  if (ext == ".ply") return MeshFormat::PLY;
  if (ext == ".off") return MeshFormat::OFF;
  throw InvalidArgument("unknown mesh format '" + ext + "' of " + path + " (expected .obj, .ply or .off)");
}

/// True when the path's extension is a mesh format readMesh understands.
inline bool isMeshPath(const std::string& path) {
  const std::string ext = detail::extension(path);
  return ext == ".obj" || ext == ".ply" || ext == ".off";
}

/// Parses mesh data held in memory in the given format.
template <class Scalar = double>
TriangleMesh<Scalar> parseMesh(std::string_view data, MeshFormat format, const std::string& name = "<mesh>") {
  switch (format) {
    case MeshFormat::OBJ: return parseOBJ<Scalar>(data, name);
    case MeshFormat::PLY: return parsePLY<Scalar>(data, name);
    case MeshFormat::OFF: return parseOFF<Scalar>(data, name);
  }
  throw InvalidArgument("parseMesh: unknown format");
}

/// Reads an OBJ, PLY or OFF file (by extension). Throws InvalidArgument (unknown extension),
/// IOError or ParseError.
template <class Scalar = double>
TriangleMesh<Scalar> readMesh(const std::string& path) {
  switch (meshFormatFromPath(path)) {
    case MeshFormat::OBJ: return readOBJ<Scalar>(path);
    case MeshFormat::PLY: return readPLY<Scalar>(path);
    case MeshFormat::OFF: return readOFF<Scalar>(path);
  }
  throw InvalidArgument("readMesh: unknown format");
}

/// Writes a mesh as OBJ, PLY or OFF (by extension), atomically, keeping the UVs, normals and
/// colors the format can hold (OFF cannot hold per-corner UVs).
template <class Scalar>
void writeMesh(const std::string& path, const TriangleMesh<Scalar>& mesh, const MeshWriteOptions& options = {}) {
  switch (meshFormatFromPath(path)) {
    case MeshFormat::OBJ: {
      ObjWriteOptions o;
      o.writeUVs = options.writeUVs;
      o.writeNormals = options.writeNormals;
      o.writeColors = options.writeColors;
      writeOBJ(path, mesh, o);
      return;
    }
    case MeshFormat::PLY: {
      PlyWriteOptions o;
      o.format = options.plyFormat;
      o.writeUVs = options.writeUVs;
      o.writeNormals = options.writeNormals;
      o.writeColors = options.writeColors;
      writePLY(path, mesh, o);
      return;
    }
    case MeshFormat::OFF: {
      TriangleMesh<Scalar> copy;
      const TriangleMesh<Scalar>* m = &mesh;
      if (!options.writeUVs || !options.writeNormals || !options.writeColors) {
        copy = mesh;
        if (!options.writeUVs) { copy.uvs.resize(0, 2); copy.uvFaces.resize(0, 3); }
        if (!options.writeNormals) copy.normals.resize(0, 3);
        if (!options.writeColors) copy.colors.resize(0, 3);
        m = &copy;
      }
      writeOFF(path, *m);
      return;
    }
  }
}

}  // namespace morphage
