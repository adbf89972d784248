// `morphage convert IN OUT`: mesh format conversion between .obj, .ply and .off, keeping the
// UVs, normals and colors the output format can hold (--binary / --ascii choose the PLY body).
#include <morphage/io/mesh_io.hpp>

#include <iostream>
#include <string>

#include "command.hpp"
#include "common.hpp"

namespace {

void setupConvert(CLI::App& app) {
  auto* cmd = app.add_subcommand("convert", "Convert a mesh between .obj, .ply and .off");
  struct Args {
    std::string in, out;
    bool binary = false, ascii = false, bigEndian = false;
    bool noUVs = false, noNormals = false, noColors = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input mesh (.obj, .ply, .off)")->required();
  cmd->add_option("OUT", a->out, "output mesh (.obj, .ply, .off)")->required();
  auto* bin = cmd->add_flag("--binary", a->binary, "PLY output: binary little endian (the default)");
  auto* asc = cmd->add_flag("--ascii", a->ascii, "PLY output: ascii");
  cmd->add_flag("--big-endian", a->bigEndian, "PLY output: binary big endian")->excludes(asc);
  bin->excludes(asc);
  cmd->add_flag("--no-uvs", a->noUVs, "drop texture coordinates");
  cmd->add_flag("--no-normals", a->noNormals, "drop normals");
  cmd->add_flag("--no-colors", a->noColors, "drop vertex colors");
  cmd->callback([a] {
    const auto outFormat = morphage::meshFormatFromPath(a->out);  // reject a bad OUT before reading
    if ((a->binary || a->ascii || a->bigEndian) && outFormat != morphage::MeshFormat::PLY)
      throw morphage_cli::OptionError("convert: --binary/--ascii/--big-endian apply only to .ply output");
    const auto m = morphage::readMesh<double>(a->in);
    morphage::MeshWriteOptions o;
    o.plyFormat = a->ascii ? morphage::PlyFormat::Ascii
                 : a->bigEndian ? morphage::PlyFormat::BinaryBigEndian
                                : morphage::PlyFormat::BinaryLittleEndian;
    o.writeUVs = !a->noUVs;
    o.writeNormals = !a->noNormals;
    o.writeColors = !a->noColors;
    if (outFormat == morphage::MeshFormat::OFF && o.writeUVs && m.uvFaces.rows() > 0)
      std::cerr << "morphage convert: warning: OFF cannot store per-corner UVs; they are dropped\n";
    if (outFormat == morphage::MeshFormat::OBJ && !m.textureFile.empty())
      std::cerr << "morphage convert: texture " << m.textureFile << " referenced through a .mtl next to " << a->out << "\n";
    morphage::writeMesh(a->out, m, o);
    std::cout << "wrote " << a->out << ": " << m.numVertices() << " vertices, " << m.numFaces() << " triangles"
              << (m.hasUVs() && o.writeUVs ? ", uvs" : "") << (m.hasNormals() && o.writeNormals ? ", normals" : "")
              << (m.hasColors() && o.writeColors ? ", colors" : "") << "\n";
  });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setupConvert);
