//! Reading back the data arrays of the VTK XML files spheroflow writes, in any of its encodings
//! ([`crate::output::vtk_encoding`]): inline text, or appended raw binary with or without zlib blocks.
//! `render` draws a run's frames from them.

use anyhow::{Context, Result, bail, ensure};
use flate2::read::ZlibDecoder;
use std::io::Read as _;
use std::path::{Path, PathBuf};

/// A VTK XML file: its XML (up to the appended data) and the appended bytes after the `_`.
pub struct VtkFile {
    file: PathBuf,
    xml: String,
    appended: Vec<u8>,
    compressed: bool,
}

/// The value of attribute `name` in the element text `tag` (`<DataArray type="Float64" ...`).
pub fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(&tag[start..end])
}

impl VtkFile {
    /// Read the file at `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        let marker = b"<AppendedData";
        let (xml, appended) = match bytes.windows(marker.len()).position(|w| w == marker) {
            Some(at) => {
                let underscore = at
                    + bytes[at..]
                        .iter()
                        .position(|&b| b == b'_')
                        .with_context(|| format!("{}: appended data without its `_`", path.display()))?;
                (&bytes[..at], bytes[underscore + 1..].to_vec())
            }
            None => (&bytes[..], Vec::new()),
        };
        let xml = String::from_utf8(xml.to_vec()).with_context(|| format!("{}: the XML is not UTF-8", path.display()))?;
        let root = &xml[xml
            .find("<VTKFile")
            .with_context(|| format!("{} is not a VTK XML file", path.display()))?..];
        let root = &root[..root.find('>').unwrap_or(root.len())];
        if let Some(header) = attribute(root, "header_type") {
            ensure!(header == "UInt64", "{}: header_type {header}, not UInt64", path.display());
        }
        Ok(Self {
            file: path.to_path_buf(),
            compressed: attribute(root, "compressor") == Some("vtkZLibDataCompressor"),
            xml,
            appended,
        })
    }

    /// The XML of the file, up to its appended data.
    pub fn xml(&self) -> &str {
        &self.xml
    }

    /// The numbers of the `Float64` or `Int64` array `name`, as `f64`.
    pub fn array(&self, name: &str) -> Result<Vec<f64>> {
        let file = self.file.display();
        let at = self
            .xml
            .find(&format!(" Name=\"{name}\""))
            .with_context(|| format!("{file} has no array `{name}`"))?;
        let open = self.xml[..at].rfind("<DataArray").context("an array name outside a DataArray")?;
        let close = at + self.xml[at..].find('>').context("an unterminated DataArray")?;
        let tag = &self.xml[open..close];
        let kind = attribute(tag, "type").unwrap_or("");
        ensure!(kind == "Float64" || kind == "Int64", "{file}: array `{name}` is of type {kind}");
        match attribute(tag, "format") {
            Some("ascii") => {
                let body = &self.xml[close + 1..];
                let body = &body[..body.find("</DataArray>").context("an unterminated array")?];
                body.split_ascii_whitespace()
                    .map(|v| v.parse::<f64>())
                    .collect::<Result<_, _>>()
                    .with_context(|| format!("{file}: array `{name}` holds something that is not a number"))
            }
            Some("appended") => {
                let offset: usize = attribute(tag, "offset")
                    .and_then(|o| o.parse().ok())
                    .with_context(|| format!("{file}: array `{name}` has no offset"))?;
                let bytes = self.appended_bytes(offset).with_context(|| format!("{file}: array `{name}`"))?;
                ensure!(bytes.len() % 8 == 0, "{file}: array `{name}` holds {} bytes", bytes.len());
                Ok(bytes
                    .chunks_exact(8)
                    .map(|c| {
                        let word: [u8; 8] = c.try_into().expect("chunks of 8");
                        if kind == "Int64" {
                            i64::from_le_bytes(word) as f64
                        } else {
                            f64::from_le_bytes(word)
                        }
                    })
                    .collect())
            }
            other => bail!("{file}: array `{name}` has format {other:?}"),
        }
    }

    /// The bytes of the appended array at `offset`, decompressed where the file is compressed.
    fn appended_bytes(&self, offset: usize) -> Result<Vec<u8>> {
        let word = |k: usize| -> Result<usize> {
            let at = offset + 8 * k;
            let bytes = self.appended.get(at..at + 8).context("the appended data ends inside a header")?;
            Ok(u64::from_le_bytes(bytes.try_into().expect("8 bytes")) as usize)
        };
        let body = |start: usize, len: usize| {
            self.appended
                .get(start..start + len)
                .context("the appended data ends inside an array")
        };
        if !self.compressed {
            return Ok(body(offset + 8, word(0)?)?.to_vec());
        }
        let (blocks, block_size, partial) = (word(0)?, word(1)?, word(2)?);
        let mut start = offset + 8 * (3 + blocks);
        let mut out = Vec::new();
        for k in 0..blocks {
            let size = word(3 + k)?;
            let mut block = Vec::new();
            ZlibDecoder::new(body(start, size)?)
                .read_to_end(&mut block)
                .context("a block that is not a zlib stream")?;
            let expected = if k + 1 == blocks && partial > 0 { partial } else { block_size };
            ensure!(block.len() == expected, "a block of {} bytes, not {expected}", block.len());
            out.extend(block);
            start += size;
        }
        Ok(out)
    }
}
