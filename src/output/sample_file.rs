//! The sample file `samples.bin` of a run: every [`Sample`] the run took (`output.sampling`),
//! appended as the run goes, so the analyses of SPEC §7 can be redone without rerunning.
//!
//! Format version 1, every number little-endian:
//!
//! - **header**, [`HEADER_BYTES`] bytes: the magic `SFSAMPLE` (8 bytes); the format version
//!   (u32); the particle count N (u64); the DEM time step, the sampling interval and the time of
//!   the first sample (s, f64 each, as run: whole numbers of steps); the CRC32 of the 44 bytes
//!   before it (u32).
//! - **one record per sample**, `20 + 48 N` bytes: the time (s, f64); the pressure drop (Pa, f64;
//!   NaN for a run without gas); then four columns of N × 3 f32 in particle order: the centres (m),
//!   the unit axes, the velocities (m/s) and the angular momenta (kg m²/s); last the CRC32 of the
//!   record's bytes before it (u32). Times increase from record to record.
//!
//! The writer writes the header whole (a temporary file renamed) and each record in one write, so
//! a run that stops midway leaves whole records and at most one incomplete last record. A reader
//! takes every whole, verified record before such a tail and reports the tail as an
//! [`IncompleteTail`] (a warning); a record that fails its CRC with records after it is an error.

use crate::output::atomic::write_atomic;
use crate::output::sample::{ParticleSample, Sample};
use glam::Vec3;
use std::cmp::Ordering;
use std::fs::{File, OpenOptions};
use std::io::{BufReader, ErrorKind, Read, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Name of the sample file in a run's output folder.
pub const SAMPLES_FILE: &str = "samples.bin";

/// First bytes of every sample file.
pub const MAGIC: [u8; 8] = *b"SFSAMPLE";

/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Length of the header (bytes).
pub const HEADER_BYTES: u64 = 48;

/// Bytes of a record before its particles: time and pressure drop.
const RECORD_LEAD: u64 = 16;

/// Bytes per particle in a record: 12 f32.
const PARTICLE_BYTES: u64 = 48;

/// Bytes of a record's CRC.
const CRC_BYTES: u64 = 4;

/// What the header of a sample file says about its run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleHeader {
    /// Particles in every sample.
    pub particle_count: usize,
    /// DEM time step of the run (s).
    pub time_step: f64,
    /// Simulated time between samples (s).
    pub interval: f64,
    /// Time of the first sample (s).
    pub start: f64,
}

impl SampleHeader {
    /// Length of one record of this file (bytes); `None` when it would not fit in a `u64`.
    pub fn record_bytes(&self) -> Option<u64> {
        (self.particle_count as u64)
            .checked_mul(PARTICLE_BYTES)?
            .checked_add(RECORD_LEAD + CRC_BYTES)
    }

    fn encode(&self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(HEADER_BYTES as usize);
        bytes.extend_from_slice(&MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(self.particle_count as u64).to_le_bytes());
        for v in [self.time_step, self.interval, self.start] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let crc = crc32fast::hash(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        bytes
    }
}

/// Why a sample file cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum SampleFileError {
    /// The file could not be opened or read.
    #[error("cannot read {}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file could not be created or written.
    #[error("cannot write {}", file.display())]
    Write {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not a sample file.
    #[error("{}: not a spheroflow sample file: it starts with {found:?}, not {:?}", file.display(), String::from_utf8_lossy(&MAGIC))]
    BadMagic {
        /// The file.
        file: PathBuf,
        /// Its first bytes, as text.
        found: String,
    },
    /// The file is of another format version.
    #[error("{}: sample file format version {version}; this build reads version {FORMAT_VERSION}", file.display())]
    OtherVersion {
        /// The file.
        file: PathBuf,
        /// The version the file says it is.
        version: u32,
    },
    /// The file ends inside its header.
    #[error("{}: truncated header: the file has {length} bytes, the header {HEADER_BYTES}", file.display())]
    TruncatedHeader {
        /// The file.
        file: PathBuf,
        /// The file's length (bytes).
        length: u64,
    },
    /// The header is damaged or says something impossible.
    #[error("{}: corrupt header: {reason}", file.display())]
    CorruptHeader {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A record with records after it fails its CRC.
    #[error("{}: record {record} (bytes {offset} to {}) fails its CRC (stored {stored:08x}, computed {computed:08x}): the file is corrupt", file.display(), offset + length)]
    CrcMismatch {
        /// The file.
        file: PathBuf,
        /// Index of the record (0 is the first).
        record: usize,
        /// Byte offset of the record in the file.
        offset: u64,
        /// Length of the record (bytes).
        length: u64,
        /// The CRC stored after the record.
        stored: u32,
        /// The CRC of the record's bytes.
        computed: u32,
    },
    /// A record ends before its length: the file shrank after it was opened.
    #[error("{}: record {record} (from byte {offset}) ends early: the file changed after it was opened", file.display())]
    TruncatedRecord {
        /// The file.
        file: PathBuf,
        /// Index of the record.
        record: usize,
        /// Byte offset of the record.
        offset: u64,
    },
    /// A sample has another number of particles than the file.
    #[error("{}: sample {record} at t = {time} s has {found} particles; the file holds {expected}", file.display())]
    ParticleCountMismatch {
        /// The file.
        file: PathBuf,
        /// Index the sample would have.
        record: usize,
        /// The sample's time (s).
        time: f64,
        /// Particles in the file's header.
        expected: usize,
        /// Particles in the sample.
        found: usize,
    },
    /// A run to continue holds fewer samples than its checkpoint says it had written.
    #[error("{}: holds {length} bytes, fewer than the {records} samples the checkpoint says the run had written", file.display())]
    FewerSamplesThanCheckpoint {
        /// The file.
        file: PathBuf,
        /// Samples the checkpoint counts.
        records: usize,
        /// The file's length (bytes).
        length: u64,
    },
    /// A sample is not later than the one before it.
    #[error("{}: record {record} at t = {time} s is not after the record before it (t = {previous} s)", file.display())]
    TimeOrder {
        /// The file.
        file: PathBuf,
        /// Index of the record.
        record: usize,
        /// Its time (s).
        time: f64,
        /// Time of the record before it (s).
        previous: f64,
    },
}

/// The incomplete last record of a sample file whose run stopped while writing it: the reader
/// leaves it out and reports it (a warning, shown by its `Display`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IncompleteTail {
    /// The file.
    pub file: PathBuf,
    /// Index of the incomplete record (the number of whole records before it).
    pub record: usize,
    /// Byte offset where it starts.
    pub offset: u64,
    /// Bytes of it in the file.
    pub bytes: u64,
    /// Length of a whole record.
    pub record_bytes: u64,
}

impl std::fmt::Display for IncompleteTail {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let state = if self.bytes < self.record_bytes {
            format!("incomplete ({} of {} bytes)", self.bytes, self.record_bytes)
        } else {
            "whole but fails its CRC".to_string()
        };
        write!(
            f,
            "{}: the last record ({}, from byte {}) is {state}, as a run stopped while writing it leaves it: it is left out and the {} records before it are read",
            self.file.display(),
            self.record,
            self.offset,
            self.record
        )
    }
}

/// Appends samples to a sample file during a run.
#[derive(Debug)]
pub struct SampleWriter {
    file: File,
    path: PathBuf,
    header: SampleHeader,
    record_bytes: u64,
    records: usize,
    length: u64,
    last_time: Option<f64>,
    buffer: Vec<u8>,
}

impl SampleWriter {
    /// Start a sample file at `path` holding the header alone, replacing any file there.
    pub fn create(path: &Path, header: SampleHeader) -> Result<Self, SampleFileError> {
        let write_error = |source| SampleFileError::Write {
            file: path.to_path_buf(),
            source,
        };
        let record_bytes = addressable_record_bytes(path, &header)?;
        write_atomic(path, &header.encode()).map_err(write_error)?;
        let file = OpenOptions::new().append(true).open(path).map_err(write_error)?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            header,
            record_bytes,
            records: 0,
            length: HEADER_BYTES,
            last_time: None,
            buffer: Vec::new(),
        })
    }

    /// Continue the sample file at `path` of a run stopped when it held `records` samples: the
    /// samples after those are cut off and new ones are appended. A file whose header is not
    /// `header`, or that holds fewer samples, is refused.
    pub fn resume(path: &Path, header: SampleHeader, records: usize) -> Result<Self, SampleFileError> {
        let write_error = |source| SampleFileError::Write {
            file: path.to_path_buf(),
            source,
        };
        let record_bytes = addressable_record_bytes(path, &header)?;
        let mut file = OpenOptions::new().read(true).write(true).open(path).map_err(write_error)?;
        let length = file.metadata().map_err(write_error)?.len();
        let kept = (records as u64).checked_mul(record_bytes).and_then(|b| b.checked_add(HEADER_BYTES));
        let Some(kept) = kept.filter(|&k| k <= length) else {
            return Err(SampleFileError::FewerSamplesThanCheckpoint {
                file: path.to_path_buf(),
                records,
                length,
            });
        };
        let mut stored = vec![0u8; HEADER_BYTES as usize];
        file.read_exact(&mut stored).map_err(write_error)?;
        if stored != header.encode() {
            return Err(SampleFileError::CorruptHeader {
                file: path.to_path_buf(),
                reason: "its header is not the header of the run being continued".into(),
            });
        }
        let last_time = if records == 0 {
            None
        } else {
            let mut time = [0u8; 8];
            file.seek(SeekFrom::Start(kept - record_bytes)).map_err(write_error)?;
            file.read_exact(&mut time).map_err(write_error)?;
            Some(f64::from_le_bytes(time))
        };
        file.set_len(kept).map_err(write_error)?;
        file.seek(SeekFrom::End(0)).map_err(write_error)?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            header,
            record_bytes,
            records,
            length: kept,
            last_time,
            buffer: Vec::new(),
        })
    }

    /// Append `sample` as one record, handed to the operating system in one write (no buffering
    /// in the program). A failed write is cut off again, so the file stays whole.
    pub fn append(&mut self, sample: &Sample) -> Result<(), SampleFileError> {
        if sample.particles.len() != self.header.particle_count {
            return Err(SampleFileError::ParticleCountMismatch {
                file: self.path.clone(),
                record: self.records,
                time: sample.time,
                expected: self.header.particle_count,
                found: sample.particles.len(),
            });
        }
        if let Some(previous) = self.last_time.filter(|&t| sample.time.partial_cmp(&t) != Some(Ordering::Greater)) {
            return Err(SampleFileError::TimeOrder {
                file: self.path.clone(),
                record: self.records,
                time: sample.time,
                previous,
            });
        }
        encode_record(sample, &mut self.buffer);
        if let Err(source) = self.file.write_all(&self.buffer) {
            // Best effort: the run fails with `source` either way, and a tail left by a failed
            // cut is reported by the reader.
            let _ = self.file.set_len(self.length);
            return Err(SampleFileError::Write {
                file: self.path.clone(),
                source,
            });
        }
        self.length += self.record_bytes;
        self.records += 1;
        self.last_time = Some(sample.time);
        Ok(())
    }

    /// Records written so far.
    pub fn records(&self) -> usize {
        self.records
    }

    /// Flush what was appended so far to disk.
    pub fn sync(&mut self) -> Result<(), SampleFileError> {
        self.file.sync_all().map_err(|source| SampleFileError::Write {
            file: self.path.clone(),
            source,
        })
    }

    /// Flush the file to disk and close it.
    pub fn finish(mut self) -> Result<(), SampleFileError> {
        self.sync()
    }
}

/// The record length `header` gives, refused when it is too long to address.
fn addressable_record_bytes(path: &Path, header: &SampleHeader) -> Result<u64, SampleFileError> {
    header.record_bytes().ok_or_else(|| SampleFileError::CorruptHeader {
        file: path.to_path_buf(),
        reason: format!("{} particles make a record too long to address", header.particle_count),
    })
}

/// `sample` as a record, into `buffer`.
fn encode_record(sample: &Sample, buffer: &mut Vec<u8>) {
    buffer.clear();
    buffer.extend_from_slice(&sample.time.to_le_bytes());
    buffer.extend_from_slice(&sample.pressure_drop.unwrap_or(f64::NAN).to_le_bytes());
    let columns: [fn(&ParticleSample) -> Vec3; 4] = [|p| p.position, |p| p.axis, |p| p.velocity, |p| p.angular_momentum];
    for column in columns {
        for v in sample.particles.iter().map(column) {
            for c in v.to_array() {
                buffer.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    let crc = crc32fast::hash(buffer);
    buffer.extend_from_slice(&crc.to_le_bytes());
}

/// A verified record's bytes (its CRC left off) as a sample of `n` particles.
fn decode_record(bytes: &[u8], n: usize) -> Sample {
    let f64_at = |k: usize| f64::from_le_bytes(std::array::from_fn(|i| bytes[k + i]));
    let f32s: Vec<f32> = bytes[RECORD_LEAD as usize..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let vector = |column: usize, p: usize| Vec3::from_slice(&f32s[3 * (column * n + p)..3 * (column * n + p) + 3]);
    let pressure_drop = f64_at(8);
    Sample {
        time: f64_at(0),
        pressure_drop: (!pressure_drop.is_nan()).then_some(pressure_drop),
        particles: (0..n)
            .map(|p| ParticleSample {
                position: vector(0, p),
                axis: vector(1, p),
                velocity: vector(2, p),
                angular_momentum: vector(3, p),
            })
            .collect(),
    }
}

/// Whether `record` (a whole record, CRC last) verifies; the stored and computed CRC when not.
fn crc_failure(record: &[u8]) -> Option<(u32, u32)> {
    let (body, tail) = record.split_at(record.len() - CRC_BYTES as usize);
    let stored = u32::from_le_bytes([tail[0], tail[1], tail[2], tail[3]]);
    let computed = crc32fast::hash(body);
    (stored != computed).then_some((stored, computed))
}

/// An opened sample file: its header, the times of its whole records (every record verified once
/// on opening, one record in memory at a time) and its incomplete tail, if any.
#[derive(Debug)]
pub struct SampleReader {
    path: PathBuf,
    header: SampleHeader,
    record_bytes: u64,
    times: Vec<f64>,
    tail: Option<IncompleteTail>,
}

impl SampleReader {
    /// Open the sample file at `path`: read its header and verify every record.
    pub fn open(path: &Path) -> Result<Self, SampleFileError> {
        let file_error = |source| SampleFileError::Read {
            file: path.to_path_buf(),
            source,
        };
        let file = File::open(path).map_err(file_error)?;
        let length = file.metadata().map_err(file_error)?.len();
        let mut input = BufReader::new(file);
        let header = read_header(&mut input, path, length)?;
        let record_bytes = addressable_record_bytes(path, &header)?;
        let whole = (length - HEADER_BYTES) / record_bytes;
        let rest = (length - HEADER_BYTES) % record_bytes;
        let mut times = Vec::new();
        let mut tail = None;
        let mut record = Vec::new();
        for k in 0..whole {
            let index = k as usize;
            let offset = HEADER_BYTES + k * record_bytes;
            read_record(&mut input, &mut record, record_bytes, path, index, offset)?;
            if let Some((stored, computed)) = crc_failure(&record) {
                if k + 1 == whole && rest == 0 {
                    tail = Some(IncompleteTail {
                        file: path.to_path_buf(),
                        record: index,
                        offset,
                        bytes: record_bytes,
                        record_bytes,
                    });
                    break;
                }
                return Err(SampleFileError::CrcMismatch {
                    file: path.to_path_buf(),
                    record: index,
                    offset,
                    length: record_bytes,
                    stored,
                    computed,
                });
            }
            let time = f64::from_le_bytes(std::array::from_fn(|i| record[i]));
            if let Some(&previous) = times.last().filter(|&&t: &&f64| time.partial_cmp(&t) != Some(Ordering::Greater)) {
                return Err(SampleFileError::TimeOrder {
                    file: path.to_path_buf(),
                    record: index,
                    time,
                    previous,
                });
            }
            times.push(time);
        }
        if rest > 0 {
            tail = Some(IncompleteTail {
                file: path.to_path_buf(),
                record: whole as usize,
                offset: HEADER_BYTES + whole * record_bytes,
                bytes: rest,
                record_bytes,
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            record_bytes,
            times,
            tail,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What the header says.
    pub fn header(&self) -> &SampleHeader {
        &self.header
    }

    /// Time of every whole record, in order (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The incomplete last record left out, if the file has one.
    pub fn incomplete_tail(&self) -> Option<&IncompleteTail> {
        self.tail.as_ref()
    }

    /// Stream the records `range` (indices into [`Self::times`]) one at a time, each verified
    /// again as it is read.
    pub fn samples(&self, range: Range<usize>) -> Result<Samples, SampleFileError> {
        let file_error = |source| SampleFileError::Read {
            file: self.path.clone(),
            source,
        };
        let end = range.end.min(self.times.len());
        let next = range.start.min(end);
        let mut input = BufReader::new(File::open(&self.path).map_err(file_error)?);
        input
            .seek(SeekFrom::Start(HEADER_BYTES + next as u64 * self.record_bytes))
            .map_err(file_error)?;
        Ok(Samples {
            input,
            path: self.path.clone(),
            particle_count: self.header.particle_count,
            record_bytes: self.record_bytes,
            next,
            end,
            record: Vec::new(),
        })
    }
}

/// Read and check the header of a file of `length` bytes.
fn read_header(input: &mut impl Read, path: &Path, length: u64) -> Result<SampleHeader, SampleFileError> {
    let mut bytes = [0u8; HEADER_BYTES as usize];
    let present = length.min(HEADER_BYTES) as usize;
    input.read_exact(&mut bytes[..present]).map_err(|source| SampleFileError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    let magic_present = present.min(MAGIC.len());
    if bytes[..magic_present] != MAGIC[..magic_present] {
        return Err(SampleFileError::BadMagic {
            file: path.to_path_buf(),
            found: String::from_utf8_lossy(&bytes[..magic_present]).into_owned(),
        });
    }
    let truncated = || SampleFileError::TruncatedHeader {
        file: path.to_path_buf(),
        length,
    };
    if present < 12 {
        return Err(truncated());
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != FORMAT_VERSION {
        return Err(SampleFileError::OtherVersion {
            file: path.to_path_buf(),
            version,
        });
    }
    if length < HEADER_BYTES {
        return Err(truncated());
    }
    let corrupt = |reason: String| SampleFileError::CorruptHeader {
        file: path.to_path_buf(),
        reason,
    };
    let stored = u32::from_le_bytes([bytes[44], bytes[45], bytes[46], bytes[47]]);
    let computed = crc32fast::hash(&bytes[..44]);
    if stored != computed {
        return Err(corrupt(format!("it fails its CRC (stored {stored:08x}, computed {computed:08x})")));
    }
    let u64_at = |k: usize| u64::from_le_bytes(std::array::from_fn(|i| bytes[k + i]));
    let f64_at = |k: usize| f64::from_bits(u64_at(k));
    let count = u64_at(12);
    let particle_count = usize::try_from(count).map_err(|_| corrupt(format!("{count} particles do not fit in memory")))?;
    let header = SampleHeader {
        particle_count,
        time_step: f64_at(20),
        interval: f64_at(28),
        start: f64_at(36),
    };
    if !(header.time_step.is_finite() && header.time_step > 0.0 && header.interval.is_finite() && header.interval > 0.0) {
        return Err(corrupt(format!(
            "time step {} s and interval {} s must be finite and > 0",
            header.time_step, header.interval
        )));
    }
    Ok(header)
}

/// Read record `index` (at `offset`, `record_bytes` long) into `record`.
fn read_record(
    input: &mut impl Read,
    record: &mut Vec<u8>,
    record_bytes: u64,
    path: &Path,
    index: usize,
    offset: u64,
) -> Result<(), SampleFileError> {
    record.resize(record_bytes as usize, 0);
    input.read_exact(record).map_err(|source| match source.kind() {
        ErrorKind::UnexpectedEof => SampleFileError::TruncatedRecord {
            file: path.to_path_buf(),
            record: index,
            offset,
        },
        _ => SampleFileError::Read {
            file: path.to_path_buf(),
            source,
        },
    })
}

/// The samples of a range of records, read one record at a time. After an error it ends.
#[derive(Debug)]
pub struct Samples {
    input: BufReader<File>,
    path: PathBuf,
    particle_count: usize,
    record_bytes: u64,
    next: usize,
    end: usize,
    record: Vec<u8>,
}

impl Iterator for Samples {
    type Item = Result<Sample, SampleFileError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.end {
            return None;
        }
        let index = self.next;
        let offset = HEADER_BYTES + index as u64 * self.record_bytes;
        let result = read_record(&mut self.input, &mut self.record, self.record_bytes, &self.path, index, offset).and_then(|()| {
            match crc_failure(&self.record) {
                Some((stored, computed)) => Err(SampleFileError::CrcMismatch {
                    file: self.path.clone(),
                    record: index,
                    offset,
                    length: self.record_bytes,
                    stored,
                    computed,
                }),
                None => Ok(decode_record(
                    &self.record[..self.record.len() - CRC_BYTES as usize],
                    self.particle_count,
                )),
            }
        });
        self.next = if result.is_ok() { index + 1 } else { self.end };
        Some(result)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (0, Some(self.end - self.next))
    }
}
