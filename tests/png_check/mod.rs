//! Decoding the PNG figures the program writes, for the tests that check them (analyses,
//! closures).

/// The PNG file `file` decoded: its frame's description and its pixels' bytes.
pub fn decode_png(file: &std::path::Path) -> (png::OutputInfo, Vec<u8>) {
    let bytes = std::fs::read(file).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let mut pixels = vec![0; reader.output_buffer_size().expect("a frame of sensible size")];
    let info = reader.next_frame(&mut pixels).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    pixels.truncate(info.buffer_size());
    (info, pixels)
}
