// Mesh file I/O, kept out of TriangleMesh itself (as Draco keeps its codecs out
// of draco::Mesh). Formats: PLY (ASCII and binary, read and write), OFF (with
// COFF/NOFF vertex data, read and write) and Wavefront OBJ (read and write).
//
// Round trips are exact: coordinates are written as binary doubles (PLY binary)
// or as the shortest decimal that parses back to the same double (std::to_chars,
// never fewer digits than needed), and read with std::from_chars (correctly
// rounded). Polygons are fan-triangulated on read.
//
// Readers never throw or abort on bad input: every malformed file gives a Status
// naming the file, the line (text) or element and byte offset (binary), and the
// problem. Truncated data is kDataLoss; other malformed input kInvalidArgument;
// a missing file kNotFound; an OS read/write failure kIoError.
//
// Attribute support per format:
//   PLY: positions, normals (nx ny nz), colours (red green blue, uchar), and any
//        extra integer vertex property as int_attributes[name] (written as int).
//        Other float vertex properties, alpha, and other elements are skipped.
//   OFF: positions, normals (N), colours (C, written as 0..255 integers with
//        alpha 255). int_attributes are not stored.
//   OBJ: positions, normals (vn, referenced per corner as v//vn), colours as the
//        common `v x y z r g b` extension (0..1 floats). int_attributes are not
//        stored.
#pragma once

#include <iosfwd>
#include <string>
#include <string_view>

#include "core/mesh.h"
#include "core/status.h"

namespace hullcast {

enum class PlyFormat { kAscii, kBinaryLittleEndian };

// Reads a .ply, .off or .obj file, chosen by extension (case-insensitive).
Result<TriangleMesh> ReadMesh(const std::string& path);
// Writes by extension: .ply (binary little-endian), .off or .obj.
Status WriteMesh(const std::string& path, const TriangleMesh& mesh);

// Files.
Result<TriangleMesh> ReadPly(const std::string& path);
Result<TriangleMesh> ReadOff(const std::string& path);
Result<TriangleMesh> ReadObj(const std::string& path);
Status WritePly(const std::string& path, const TriangleMesh& mesh,
                PlyFormat format = PlyFormat::kBinaryLittleEndian);
Status WriteOff(const std::string& path, const TriangleMesh& mesh);
Status WriteObj(const std::string& path, const TriangleMesh& mesh);

// In-memory buffers; `name` is used in error messages in place of a path.
Result<TriangleMesh> ParsePly(std::string_view data, std::string_view name = "<memory>");
Result<TriangleMesh> ParseOff(std::string_view data, std::string_view name = "<memory>");
Result<TriangleMesh> ParseObj(std::string_view data, std::string_view name = "<memory>");
// Fails (kInvalidArgument) when the mesh is not IsConsistent() or, for PLY, an
// int attribute name is empty or contains whitespace.
Result<std::string> EncodePly(const TriangleMesh& mesh, PlyFormat format = PlyFormat::kBinaryLittleEndian);
Result<std::string> EncodeOff(const TriangleMesh& mesh);
Result<std::string> EncodeObj(const TriangleMesh& mesh);

// Streams (read to the end of the stream / written in one go).
Result<TriangleMesh> ReadPly(std::istream& in, std::string_view name = "<stream>");
Result<TriangleMesh> ReadOff(std::istream& in, std::string_view name = "<stream>");
Result<TriangleMesh> ReadObj(std::istream& in, std::string_view name = "<stream>");
Status WritePly(std::ostream& out, const TriangleMesh& mesh,
                PlyFormat format = PlyFormat::kBinaryLittleEndian);
Status WriteOff(std::ostream& out, const TriangleMesh& mesh);
Status WriteObj(std::ostream& out, const TriangleMesh& mesh);

}  // namespace hullcast
