//! How the data arrays of a VTK XML file are written: inline as text (`Ascii`), or as ParaView
//! writes them, appended after the XML as raw binary (`Raw`), optionally zlib-compressed
//! (`Compressed`, VTK's `vtkZLibDataCompressor`).
//!
//! Appended data is one `<AppendedData encoding="raw">` element at the end of the file: `_`, then
//! each array's bytes, which its `DataArray` finds by `offset` (bytes from the `_`). Headers are
//! `UInt64` (`header_type="UInt64"`), numbers little-endian:
//! - raw: the array's byte count, then its bytes;
//! - compressed: the number of blocks `n`, the uncompressed block size, the uncompressed size of a
//!   partial last block (0 when the last block is full), the `n` compressed block sizes, then the
//!   blocks, each a zlib stream of at most the block size of the array's bytes.

use flate2::Compression;
use flate2::write::ZlibEncoder;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::io::Write as _;

/// Uncompressed size of a compressed block, VTK's default (bytes).
pub const BLOCK_SIZE: usize = 1 << 15;

/// How the arrays of the VTK files are written (scenario key `output.vtk_format`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum VtkEncoding {
    /// Text inside each `DataArray`: larger and slower, readable by eye.
    Ascii,
    /// Appended raw binary.
    Raw,
    /// Appended binary, zlib-compressed in blocks (default, as ParaView writes).
    #[default]
    Compressed,
}

/// A VTK XML file being written: its XML text and, for the binary encodings, the appended bytes.
pub struct VtkDocument {
    encoding: VtkEncoding,
    xml: String,
    appended: Vec<u8>,
}

impl VtkDocument {
    /// A file of VTK type `kind` (`PolyData`, `ImageData`) in `encoding`, opened up to its
    /// `<VTKFile>` element.
    pub fn new(kind: &str, encoding: VtkEncoding) -> Self {
        let mut xml = String::from("<?xml version=\"1.0\"?>\n");
        let _ = match encoding {
            VtkEncoding::Ascii => writeln!(xml, r#"<VTKFile type="{kind}" version="0.1" byte_order="LittleEndian">"#),
            VtkEncoding::Raw => writeln!(
                xml,
                r#"<VTKFile type="{kind}" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
            ),
            VtkEncoding::Compressed => writeln!(
                xml,
                r#"<VTKFile type="{kind}" version="1.0" byte_order="LittleEndian" header_type="UInt64" compressor="vtkZLibDataCompressor">"#
            ),
        };
        Self {
            encoding,
            xml,
            appended: Vec::new(),
        }
    }

    /// Add XML text as it stands.
    pub fn push(&mut self, text: &str) {
        self.xml.push_str(text);
    }

    /// A `Float64` array `name` of `components` numbers per tuple.
    pub fn float_array(&mut self, name: &str, components: usize, values: &[f64]) {
        let shape = if components == 1 {
            String::new()
        } else {
            format!(r#" NumberOfComponents="{components}""#)
        };
        let open = format!(r#"        <DataArray type="Float64" Name="{name}"{shape}"#);
        let lines = || {
            values
                .chunks(components.max(1))
                .map(|tuple| tuple.iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(" "))
                .collect()
        };
        self.array(&open, lines, || values.iter().flat_map(|v| v.to_le_bytes()).collect());
    }

    /// An `Int64` array `name` of one number per tuple.
    pub fn int_array(&mut self, name: &str, values: &[i64]) {
        let open = format!(r#"        <DataArray type="Int64" Name="{name}""#);
        let lines = || values.iter().map(i64::to_string).collect();
        self.array(&open, lines, || values.iter().flat_map(|v| v.to_le_bytes()).collect());
    }

    /// The array opened by `open`: in ASCII its `lines` (one tuple each) inside the element,
    /// otherwise its little-endian `bytes`, appended. Only the form written is made.
    fn array(&mut self, open: &str, lines: impl FnOnce() -> Vec<String>, bytes: impl FnOnce() -> Vec<u8>) {
        if self.encoding == VtkEncoding::Ascii {
            let _ = writeln!(self.xml, r#"{open} format="ascii">"#);
            for line in lines() {
                let _ = writeln!(self.xml, "          {line}");
            }
            self.xml.push_str("        </DataArray>\n");
        } else {
            self.appended_array(open, &bytes());
        }
    }

    /// The array's `DataArray` element pointing at its bytes, appended in the encoding's form.
    fn appended_array(&mut self, open: &str, bytes: &[u8]) {
        let _ = writeln!(self.xml, r#"{open} format="appended" offset="{}"/>"#, self.appended.len());
        if self.encoding == VtkEncoding::Compressed {
            let blocks: Vec<Vec<u8>> = bytes.chunks(BLOCK_SIZE).map(compress).collect();
            let partial = bytes.len() % BLOCK_SIZE;
            let header = [blocks.len(), BLOCK_SIZE, partial]
                .into_iter()
                .chain(blocks.iter().map(Vec::len))
                .flat_map(|v| (v as u64).to_le_bytes());
            self.appended.extend(header);
            for block in blocks {
                self.appended.extend(block);
            }
        } else {
            self.appended.extend((bytes.len() as u64).to_le_bytes());
            self.appended.extend_from_slice(bytes);
        }
    }

    /// The whole file: the XML so far, the appended data (for the binary encodings) and the
    /// closing `</VTKFile>`.
    pub fn finish(self) -> Vec<u8> {
        let mut out = self.xml.into_bytes();
        if self.encoding != VtkEncoding::Ascii {
            out.extend_from_slice(b"  <AppendedData encoding=\"raw\">\n   _");
            out.extend(self.appended);
            out.extend_from_slice(b"\n  </AppendedData>\n");
        }
        out.extend_from_slice(b"</VTKFile>\n");
        out
    }
}

/// One block as a zlib stream, at the fast level: the frames of a large bed are written while it
/// runs.
fn compress(block: &[u8]) -> Vec<u8> {
    let mut encoder = ZlibEncoder::new(Vec::with_capacity(block.len() / 2), Compression::fast());
    encoder.write_all(block).expect("writing to memory does not fail");
    encoder.finish().expect("writing to memory does not fail")
}
