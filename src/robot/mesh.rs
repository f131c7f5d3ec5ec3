//! Mesh files as untrusted input: read through [`crate::input`] with the mesh cap, their format
//! told from their bytes (never from their name alone), their vertices checked before any
//! geometry is made of them.

use std::path::Path;

use crate::input::{MESH_LIMIT, read_bytes};

/// A mesh format the simulator reads or Rerun draws, as its bytes show it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// STL, binary (84 + 50·n bytes) or ASCII (`solid` … `facet`).
    Stl,
    /// Wavefront OBJ text.
    Obj,
    /// glTF JSON, its buffers and images embedded (`data:` URIs).
    Gltf,
    /// Binary glTF (GLB).
    Glb,
}

impl MeshFormat {
    /// The format a file name promises, from its extension.
    pub(super) fn from_name(path: &Path) -> Option<Self> {
        let extension = path.extension()?.to_str()?.to_ascii_lowercase();
        match extension.as_str() {
            "stl" => Some(MeshFormat::Stl),
            "obj" => Some(MeshFormat::Obj),
            "gltf" => Some(MeshFormat::Gltf),
            "glb" => Some(MeshFormat::Glb),
            _ => None,
        }
    }

    /// The media type Rerun's `Asset3D` is given.
    pub fn media_type(self) -> &'static str {
        match self {
            MeshFormat::Stl => "model/stl",
            MeshFormat::Obj => "model/obj",
            MeshFormat::Gltf => "model/gltf+json",
            MeshFormat::Glb => "model/gltf-binary",
        }
    }

    fn name(self) -> &'static str {
        match self {
            MeshFormat::Stl => "STL",
            MeshFormat::Obj => "OBJ",
            MeshFormat::Gltf => "glTF",
            MeshFormat::Glb => "GLB",
        }
    }
}

/// The bytes of the mesh file `path` (canonical, resolved), capped at [`MESH_LIMIT`], checked
/// to be a mesh of the format its extension names: `(format, bytes)`, or why not (a sentence
/// fragment following the file name).
pub(super) fn read_mesh(path: &Path) -> Result<(MeshFormat, Vec<u8>), String> {
    let format = MeshFormat::from_name(path).ok_or_else(|| {
        format!(
            "({}) is not named .stl, .obj, .gltf or .glb: expected a mesh in one of these formats",
            path.display()
        )
    })?;
    let bytes = read_bytes(path, MESH_LIMIT, "a mesh").map_err(|e| format!("({e})"))?;
    check_content(format, &bytes).map_err(|why| {
        format!(
            "({}) is not a {} mesh: {why}",
            path.display(),
            format.name()
        )
    })?;
    Ok((format, bytes))
}

/// Whether `bytes` hold a mesh of `format`: why not otherwise.
pub(super) fn check_content(format: MeshFormat, bytes: &[u8]) -> Result<(), String> {
    match format {
        MeshFormat::Stl => {
            if binary_stl_triangles(bytes).is_some() || is_ascii_stl(bytes) {
                Ok(())
            } else {
                Err(format!(
                    "{} bytes, neither binary (84 + 50·n bytes, n read at byte 80) nor ASCII \
                     (`solid` then `facet`)",
                    bytes.len()
                ))
            }
        }
        MeshFormat::Obj => check_obj(bytes),
        MeshFormat::Gltf => {
            let json: serde_json::Value = serde_json::from_slice(bytes)
                .map_err(|e| format!("not JSON ({e}), expected a glTF document"))?;
            check_gltf_json(&json)
        }
        MeshFormat::Glb => check_glb(bytes),
    }
}

/// The number of triangles of a binary STL, if `bytes` are one (84 + 50·n bytes).
fn binary_stl_triangles(bytes: &[u8]) -> Option<usize> {
    let count = u32::from_le_bytes(bytes.get(80..84)?.try_into().ok()?) as u64;
    (bytes.len() as u64 == 84 + 50 * count).then_some(count as usize)
}

fn is_ascii_stl(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(1024)];
    let text = String::from_utf8_lossy(head);
    let text = text.trim_start();
    text.starts_with("solid")
        && text[5..].starts_with(|c: char| c.is_ascii_whitespace())
        && text.contains("facet")
}

/// The keywords an OBJ line may start with.
const OBJ_KEYWORDS: &[&str] = &[
    "v",
    "vt",
    "vn",
    "vp",
    "f",
    "l",
    "p",
    "o",
    "g",
    "s",
    "mg",
    "mtllib",
    "usemtl",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "lod",
    "usemap",
    "maplib",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "bevel",
    "c_interp",
    "d_interp",
];

/// Every line an OBJ statement or a comment, at least one vertex and one face.
fn check_obj(bytes: &[u8]) -> Result<(), String> {
    let (mut vertices, mut faces) = (false, false);
    for (number, line) in bytes.split(|b| *b == b'\n').enumerate() {
        let line = String::from_utf8_lossy(line);
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let keyword = line.split_ascii_whitespace().next().unwrap_or("");
        if !OBJ_KEYWORDS.contains(&keyword) {
            return Err(format!(
                "line {} starts with {}, expected an OBJ statement (v, f, …)",
                number + 1,
                crate::input::shorten(&format!("{keyword:?}"), 40)
            ));
        }
        vertices |= keyword == "v";
        faces |= keyword == "f";
    }
    if !(vertices && faces) {
        return Err("no `v` vertex or no `f` face, expected both".into());
    }
    Ok(())
}

/// A glTF document whose buffers and images are all embedded: one file, the one checked.
fn check_gltf_json(json: &serde_json::Value) -> Result<(), String> {
    let version = json
        .get("asset")
        .and_then(|a| a.get("version"))
        .and_then(|v| v.as_str());
    if version.is_none() {
        return Err("no asset.version, expected a glTF document".into());
    }
    for key in ["buffers", "images"] {
        let Some(items) = json.get(key).and_then(|v| v.as_array()) else {
            continue;
        };
        for (i, item) in items.iter().enumerate() {
            if let Some(uri) = item.get("uri").and_then(|u| u.as_str())
                && !uri.starts_with("data:")
            {
                return Err(format!(
                    "{key}[{i}].uri is {}, expected an embedded `data:` URI (a glTF is \
                     recorded as one file: convert it to .glb or embed its buffers)",
                    crate::input::shorten(&format!("{uri:?}"), 60)
                ));
            }
        }
    }
    Ok(())
}

/// GLB: magic `glTF`, version 2, the declared length the file's, a JSON chunk first.
fn check_glb(bytes: &[u8]) -> Result<(), String> {
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|w| u32::from_le_bytes(w.try_into().unwrap_or([0; 4])))
    };
    if bytes.get(..4) != Some(b"glTF") {
        return Err("no `glTF` magic at byte 0".into());
    }
    if word(4) != Some(2) {
        return Err(format!("version {:?}, expected 2", word(4)));
    }
    if word(8).map(|l| l as usize) != Some(bytes.len()) {
        return Err(format!(
            "declares {:?} bytes, the file has {}",
            word(8),
            bytes.len()
        ));
    }
    let json_length = word(12).unwrap_or(0) as usize;
    if word(16) != Some(0x4E4F_534A) || 20 + json_length > bytes.len() {
        return Err("no JSON chunk after the header".into());
    }
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_length])
        .map_err(|e| format!("its JSON chunk does not parse ({e})"))?;
    check_gltf_json(&json)
}

/// The vertices of an STL or OBJ mesh checked by [`check_content`] (every triangle's three,
/// repeats included), or why there are none.
pub(super) fn vertices(format: MeshFormat, bytes: &[u8]) -> Result<Vec<[f32; 3]>, String> {
    match format {
        MeshFormat::Stl => match binary_stl_triangles(bytes) {
            Some(count) => Ok(bytes[84..84 + 50 * count]
                .chunks_exact(50)
                .flat_map(|t| {
                    (0..3).map(move |v| {
                        let f = |k: usize| {
                            let at = 12 + 12 * v + 4 * k;
                            f32::from_le_bytes([t[at], t[at + 1], t[at + 2], t[at + 3]])
                        };
                        [f(0), f(1), f(2)]
                    })
                })
                .collect()),
            None => {
                let mut cursor = std::io::Cursor::new(bytes);
                let reader = stl_io::create_stl_reader(&mut cursor)
                    .map_err(|e| format!("is not a readable ASCII STL: {e}"))?;
                let mut points = Vec::new();
                for triangle in reader {
                    let triangle =
                        triangle.map_err(|e| format!("is not a readable ASCII STL: {e}"))?;
                    points.extend(triangle.vertices.iter().map(|v| v.0));
                }
                Ok(points)
            }
        },
        MeshFormat::Obj => {
            // Collision hulls need no materials: `mtllib` is never followed.
            let (models, _) = tobj::load_obj_buf(
                &mut std::io::Cursor::new(bytes),
                &tobj::LoadOptions::default(),
                |_| Err(tobj::LoadError::OpenFileFailed),
            )
            .map_err(|e| format!("is not a readable OBJ: {e}"))?;
            Ok(models
                .iter()
                .flat_map(|m| m.mesh.positions.chunks_exact(3))
                .map(|p| [p[0], p[1], p[2]])
                .collect())
        }
        MeshFormat::Gltf | MeshFormat::Glb => Err(format!(
            "is a {} file: convex hulls are made from STL and OBJ meshes (convert it, or give \
             the link a primitive collision shape)",
            format.name()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_are_told_from_the_bytes() {
        let mut binary = vec![0u8; 84 + 50];
        binary[80] = 1;
        assert!(check_content(MeshFormat::Stl, &binary).is_ok());
        assert!(check_content(MeshFormat::Stl, &binary[..100]).is_err());
        let ascii = b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n";
        assert!(check_content(MeshFormat::Stl, ascii).is_ok());
        let passwd = b"root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1::/usr/sbin:/bin/sh\n";
        for format in [
            MeshFormat::Stl,
            MeshFormat::Obj,
            MeshFormat::Gltf,
            MeshFormat::Glb,
        ] {
            let e = check_content(format, passwd).unwrap_err();
            assert!(!e.is_empty());
        }
        assert!(
            check_content(
                MeshFormat::Obj,
                b"# box\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
            )
            .is_ok()
        );
        assert!(check_content(MeshFormat::Obj, b"v 0 0 0\n").is_err());
        let gltf = br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,AA==","byteLength":1}]}"#;
        assert!(check_content(MeshFormat::Gltf, gltf).is_ok());
        let external = br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"../../etc/passwd"}]}"#;
        let e = check_content(MeshFormat::Gltf, external).unwrap_err();
        assert!(e.contains("buffers[0].uri"), "{e}");
        let json = br#"{"asset":{"version":"2.0"}}"#;
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(((20 + json.len()) as u32).to_le_bytes());
        glb.extend((json.len() as u32).to_le_bytes());
        glb.extend(0x4E4F_534Au32.to_le_bytes());
        glb.extend(json);
        assert!(check_content(MeshFormat::Glb, &glb).is_ok());
        assert!(check_content(MeshFormat::Glb, &glb[..glb.len() - 1]).is_err());
    }
}
