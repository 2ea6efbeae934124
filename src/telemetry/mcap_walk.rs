//! A bounded reader of MCAP files (the rosbag2 storage format): the records in file order, each
//! length checked against what is left of the file before it is used, chunks decompressed by us
//! within a stated budget ([`crate::config::budget`]), and a file that ends early read up to its
//! first incomplete record.
//!
//! Why not the `mcap` crate's readers: its `MessageStream` trusts the record lengths inside a
//! decompressed chunk — one flipped byte in a zstd chunk made a length of 5.98e18 bytes that it
//! reserved at once, and the process aborted — and it refuses a file without its footer whole. The
//! format is simple enough to walk here (opcode, u64 length, body; MCAP specification, "Records"):
//!
//! - a record that runs past the end of a file that ends with the magic bytes is damage (an
//!   error naming its offset); in a file without them, the recorder died there: reading stops,
//!   and the [`Truncation`] says where and how many messages came before;
//! - a chunk's declared sizes are checked against the record and the budget before anything is
//!   decompressed; zstd output grows with what the stream really holds, never with the header's
//!   claim, and must match it; a chunk's CRC, when written, must match its records;
//! - schemas and channels are linked as the specification asks (a message needs a known channel,
//!   a channel a known schema or none, a redefinition must repeat the first);
//! - in a whole file, the summary's message count must match the messages read: a record whose
//!   opcode was damaged into one that readers skip (a chunk read as an index) is found so.
//!
//! Everything is pure: bytes in, messages out through a visitor; no allocation larger than the
//! data actually decoded.

use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Read;
use std::ops::ControlFlow;

use super::{TelemetryError, Truncation};
use crate::config::budget::{MAX_MCAP_CHUNK_BYTES, MAX_ZSTD_EXPANSION};

/// The magic bytes at both ends of an MCAP file.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Opcode and length in front of every record [bytes].
const RECORD_PREFIX: usize = 9;

const OP_HEADER: u8 = 0x01;
const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_STATISTICS: u8 = 0x0B;
const OP_DATA_END: u8 = 0x0F;

/// A schema: the message type's name and the encoding of its definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schema {
    pub name: String,
    pub encoding: String,
}

/// A channel: its topic, how its messages are encoded and their schema (none for schema id 0).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    pub topic: String,
    pub message_encoding: String,
    pub schema: Option<Schema>,
}

/// One message, handed to the visitor of [`McapFile::walk`].
#[derive(Debug, Clone, Copy)]
pub struct Message<'a> {
    /// Its number in file order, from 1, over every topic.
    pub number: usize,
    pub channel: &'a Channel,
    /// Log time [ns since the epoch].
    pub log_time: u64,
    /// The serialized payload.
    pub data: &'a [u8],
}

/// What a walk read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Walk {
    /// Messages handed to the visitor.
    pub messages: usize,
    /// Set when the file ends before its footer.
    pub truncated: Option<Truncation>,
}

/// An MCAP file whose magic and header record have been read.
#[derive(Debug, Clone)]
pub struct McapFile<'a> {
    bytes: &'a [u8],
    /// The header's profile (`ros2` for rosbag2).
    pub profile: String,
    /// The header's writing library.
    pub library: String,
    /// Where the record after the header starts.
    body: usize,
}

fn damaged(offset: usize, reason: impl Into<String>) -> TelemetryError {
    TelemetryError::McapRecord {
        offset: offset as u64,
        reason: reason.into(),
    }
}

/// The name of a record kind, for messages.
fn op_name(op: u8) -> String {
    match op {
        OP_HEADER => "header".into(),
        OP_FOOTER => "footer".into(),
        OP_SCHEMA => "schema".into(),
        OP_CHANNEL => "channel".into(),
        OP_MESSAGE => "message".into(),
        OP_CHUNK => "chunk".into(),
        0x07 => "message index".into(),
        0x08 => "chunk index".into(),
        OP_STATISTICS => "statistics".into(),
        OP_DATA_END => "data end".into(),
        other => format!("opcode 0x{other:02x}"),
    }
}

/// The fields of one record body, read in order, every length checked against what is left.
struct Fields<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Fields<'a> {
    fn new(buf: &'a [u8]) -> Self {
        Fields { buf, pos: 0 }
    }

    fn bytes(&mut self, n: u64, what: &str) -> Result<&'a [u8], String> {
        let left = self.buf.len() - self.pos;
        match usize::try_from(n) {
            Ok(n) if n <= left => {
                let out = &self.buf[self.pos..self.pos + n];
                self.pos += n;
                Ok(out)
            }
            _ => Err(format!(
                "{what} needs {n} bytes, the record has {left} left"
            )),
        }
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let b = self.bytes(N as u64, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(b);
        Ok(a)
    }

    fn u16(&mut self, what: &str) -> Result<u16, String> {
        self.array(what).map(u16::from_le_bytes)
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        self.array(what).map(u32::from_le_bytes)
    }

    fn u64(&mut self, what: &str) -> Result<u64, String> {
        self.array(what).map(u64::from_le_bytes)
    }

    /// A u32-length-prefixed UTF-8 string.
    fn string(&mut self, what: &str) -> Result<&'a str, String> {
        let n = self.u32(what)?;
        let b = self.bytes(n.into(), what)?;
        std::str::from_utf8(b).map_err(|e| format!("{what} is not UTF-8 ({e})"))
    }

    /// What is left of the record.
    fn rest(&mut self) -> &'a [u8] {
        let out = &self.buf[self.pos..];
        self.pos = self.buf.len();
        out
    }
}

/// Links schemas and channels while the records are read, and counts messages.
#[derive(Default)]
struct Links {
    schemas: HashMap<u16, Schema>,
    channels: HashMap<u16, Channel>,
    messages: usize,
}

impl Links {
    fn schema(&mut self, body: &[u8]) -> Result<(), String> {
        let mut f = Fields::new(body);
        let id = f.u16("the schema id")?;
        let s = Schema {
            name: f.string("the schema name")?.to_string(),
            encoding: f.string("the schema encoding")?.to_string(),
        };
        let n = f.u32("the schema data")?;
        f.bytes(n.into(), "the schema data")?;
        if id == 0 {
            return Err("schema id 0 is reserved (no schema)".into());
        }
        match self.schemas.get(&id) {
            Some(old) if *old != s => Err(format!(
                "schema {id} redefined as `{}`, first defined as `{}`",
                s.name, old.name
            )),
            _ => {
                self.schemas.insert(id, s);
                Ok(())
            }
        }
    }

    fn channel(&mut self, body: &[u8]) -> Result<(), String> {
        let mut f = Fields::new(body);
        let id = f.u16("the channel id")?;
        let schema_id = f.u16("the channel's schema id")?;
        let topic = f.string("the topic")?.to_string();
        let message_encoding = f.string("the message encoding")?.to_string();
        // The metadata map is skipped: a byte length and its entries.
        let n = f.u32("the channel metadata")?;
        f.bytes(n.into(), "the channel metadata")?;
        let schema = match schema_id {
            0 => None,
            s => Some(self.schemas.get(&s).cloned().ok_or_else(|| {
                format!("channel {id} (`{topic}`) names schema {s}, which is not defined before it")
            })?),
        };
        let c = Channel {
            topic,
            message_encoding,
            schema,
        };
        match self.channels.get(&id) {
            Some(old) if *old != c => Err(format!(
                "channel {id} redefined as `{}`, first defined as `{}`",
                c.topic, old.topic
            )),
            _ => {
                self.channels.insert(id, c);
                Ok(())
            }
        }
    }

    fn message<F>(&mut self, body: &[u8], visit: &mut F) -> Result<ControlFlow<()>, Visit>
    where
        F: FnMut(Message<'_>) -> Result<ControlFlow<()>, TelemetryError>,
    {
        let mut f = Fields::new(body);
        let id = f.u16("the message's channel id").map_err(Visit::Damage)?;
        f.u32("the message sequence").map_err(Visit::Damage)?;
        let log_time = f.u64("the log time").map_err(Visit::Damage)?;
        f.u64("the publish time").map_err(Visit::Damage)?;
        let data = f.rest();
        let channel = self
            .channels
            .get(&id)
            .ok_or_else(|| Visit::Damage(format!("a message on channel {id}, never defined")))?;
        self.messages += 1;
        visit(Message {
            number: self.messages,
            channel,
            log_time,
            data,
        })
        .map_err(Visit::Visitor)
    }
}

/// Why a record could not be handled: damage to name with its offset, or the visitor's error.
enum Visit {
    Damage(String),
    Visitor(TelemetryError),
}

impl<'a> McapFile<'a> {
    /// Reads the magic and the header record. A file that ends before its header is complete has
    /// nothing to recover and is an error, as is one that does not start with the magic.
    pub fn open(bytes: &'a [u8]) -> Result<Self, TelemetryError> {
        let n = bytes.len();
        if n < MAGIC.len() {
            return Err(if MAGIC.starts_with(bytes) {
                damaged(
                    0,
                    format!("the file ends at byte {n}, inside the magic bytes"),
                )
            } else {
                damaged(
                    0,
                    "not an MCAP file: it does not start with the magic bytes",
                )
            });
        }
        if &bytes[..MAGIC.len()] != MAGIC {
            return Err(damaged(
                0,
                "not an MCAP file: it does not start with the magic bytes",
            ));
        }
        let at = MAGIC.len();
        let short = || {
            damaged(
                at,
                format!("the file ends at byte {n}, inside the header record: nothing to recover"),
            )
        };
        if n - at < RECORD_PREFIX {
            return Err(short());
        }
        let (op, len) = prefix(bytes, at);
        if op != OP_HEADER {
            return Err(damaged(
                at,
                format!("the first record is a {}, not a header", op_name(op)),
            ));
        }
        let body = body_range(at, len, n).ok_or_else(short)?;
        let mut f = Fields::new(&bytes[body.clone()]);
        let bad = |e: String| damaged(at, format!("header: {e}"));
        let profile = f.string("the profile").map_err(bad)?.to_string();
        let library = f.string("the library").map_err(bad)?.to_string();
        Ok(McapFile {
            bytes,
            profile,
            library,
            body: body.end,
        })
    }

    /// Hands every message to `visit` in file order, until the footer, the end of a truncated
    /// file, or until `visit` breaks. Damage is an error naming the record's offset; the
    /// visitor's own errors are passed through.
    pub fn walk<F>(&self, mut visit: F) -> Result<Walk, TelemetryError>
    where
        F: FnMut(Message<'_>) -> Result<ControlFlow<()>, TelemetryError>,
    {
        let bytes = self.bytes;
        let n = bytes.len();
        // A file that ends with the magic claims to be whole: records must end before it.
        let sealed = n >= self.body + MAGIC.len() && bytes.ends_with(MAGIC);
        let limit = if sealed { n - MAGIC.len() } else { n };
        let mut links = Links::default();
        let mut in_data = true;
        // The summary's message count, and where its record starts.
        let mut statistics: Option<(usize, u64)> = None;
        let mut pos = self.body;
        let done = |links: &Links, truncated_at: Option<usize>| Walk {
            messages: links.messages,
            truncated: truncated_at.map(|at| Truncation {
                at_byte: n as u64,
                record_offset: at as u64,
                messages_recovered: links.messages,
            }),
        };
        loop {
            if limit - pos < RECORD_PREFIX {
                if sealed {
                    return Err(damaged(pos, "no footer record before the end magic"));
                }
                return Ok(done(&links, Some(pos)));
            }
            let (op, len) = prefix(bytes, pos);
            let Some(body) = body_range(pos, len, limit) else {
                if sealed {
                    return Err(damaged(
                        pos,
                        format!(
                            "{} record of {len} bytes: only {} are left before the end magic",
                            op_name(op),
                            limit - pos - RECORD_PREFIX
                        ),
                    ));
                }
                return Ok(done(&links, Some(pos)));
            };
            let data = &bytes[body.clone()];
            let step = match op {
                OP_FOOTER => {
                    let tail = &bytes[body.end..];
                    return if tail == MAGIC {
                        // A record whose opcode was damaged into one that is skipped (a chunk
                        // read as an index) would lose its messages silently: the summary's
                        // count finds it.
                        match statistics {
                            Some((at, count)) if count != links.messages as u64 => Err(damaged(
                                at,
                                format!(
                                    "statistics: the summary counts {count} messages, the data \
                                     section holds {} that can be read",
                                    links.messages
                                ),
                            )),
                            _ => Ok(done(&links, None)),
                        }
                    } else if MAGIC.starts_with(tail) {
                        Ok(done(&links, Some(body.end)))
                    } else {
                        Err(damaged(
                            body.end,
                            format!(
                                "{} bytes after the footer are not the end magic",
                                tail.len()
                            ),
                        ))
                    };
                }
                OP_HEADER => Err(Visit::Damage("a second header record".into())),
                OP_STATISTICS => Fields::new(data)
                    .u64("the message count")
                    .map(|count| {
                        statistics = Some((pos, count));
                        ControlFlow::Continue(())
                    })
                    .map_err(Visit::Damage),
                // The summary section repeats what the data section had: not read.
                _ if !in_data => Ok(ControlFlow::Continue(())),
                OP_SCHEMA => links
                    .schema(data)
                    .map(|_| ControlFlow::Continue(()))
                    .map_err(Visit::Damage),
                OP_CHANNEL => links
                    .channel(data)
                    .map(|_| ControlFlow::Continue(()))
                    .map_err(Visit::Damage),
                OP_MESSAGE => links.message(data, &mut visit),
                OP_CHUNK => chunk(data, &mut links, &mut visit),
                OP_DATA_END => {
                    in_data = false;
                    Ok(ControlFlow::Continue(()))
                }
                // Indexes, attachments, metadata and unknown opcodes: skipped, as the
                // specification says readers should.
                _ => Ok(ControlFlow::Continue(())),
            };
            match step {
                Ok(ControlFlow::Continue(())) => {}
                Ok(ControlFlow::Break(())) => return Ok(done(&links, None)),
                Err(Visit::Visitor(e)) => return Err(e),
                Err(Visit::Damage(reason)) => {
                    return Err(damaged(pos, format!("{}: {reason}", op_name(op))))
                }
            }
            pos = body.end;
        }
    }
}

/// The opcode and declared length of the record at `pos` (at least [`RECORD_PREFIX`] bytes left).
fn prefix(bytes: &[u8], pos: usize) -> (u8, u64) {
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[pos + 1..pos + RECORD_PREFIX]);
    (bytes[pos], u64::from_le_bytes(len))
}

/// The body of a record at `pos` declaring `len` bytes, if it ends by `limit`.
fn body_range(pos: usize, len: u64, limit: usize) -> Option<std::ops::Range<usize>> {
    let start = pos + RECORD_PREFIX;
    let len = usize::try_from(len).ok()?;
    // `then`, not `then_some`: the end is computed only once it is known to be in range (a
    // length near 2^64 overflowed `start + len` before the comparison refused it).
    (len <= limit.checked_sub(start)?).then(|| start..start + len)
}

/// Decompresses a chunk within the budget, checks its CRC and visits its records.
fn chunk<F>(body: &[u8], links: &mut Links, visit: &mut F) -> Result<ControlFlow<()>, Visit>
where
    F: FnMut(Message<'_>) -> Result<ControlFlow<()>, TelemetryError>,
{
    let damage = Visit::Damage;
    let mut f = Fields::new(body);
    f.u64("the start time").map_err(damage)?;
    f.u64("the end time").map_err(damage)?;
    let size = f.u64("the uncompressed size").map_err(damage)?;
    let crc = f.u32("the uncompressed CRC").map_err(damage)?;
    let compression = f.string("the compression").map_err(damage)?;
    let compressed = f.u64("the compressed size").map_err(damage)?;
    let records = f
        .bytes(compressed, "the compressed records")
        .map_err(damage)?;
    if size > MAX_MCAP_CHUNK_BYTES {
        return Err(damage(format!(
            "uncompressed size {size} bytes is above the budget of {MAX_MCAP_CHUNK_BYTES} bytes \
             per chunk"
        )));
    }
    let data: Cow<[u8]> = match compression {
        "" if size == compressed => Cow::Borrowed(records),
        "" => {
            return Err(damage(format!(
                "an uncompressed chunk of {compressed} bytes declares {size} bytes of records"
            )))
        }
        "zstd" => {
            if size > MAX_ZSTD_EXPANSION.saturating_mul(compressed) {
                return Err(damage(format!(
                    "uncompressed size {size} bytes from {compressed} compressed: more than zstd's \
                     largest expansion ({MAX_ZSTD_EXPANSION}×)"
                )));
            }
            Cow::Owned(unzstd(records, size).map_err(damage)?)
        }
        other => {
            return Err(damage(format!(
                "compression `{other}` is not supported (zstd or none)"
            )))
        }
    };
    if crc != 0 {
        let found = crc32fast::hash(&data);
        if found != crc {
            return Err(damage(format!(
                "CRC 0x{found:08x} of the decompressed records, the header says 0x{crc:08x}"
            )));
        }
    }
    let mut pos = 0;
    while pos < data.len() {
        let inner = |reason: String| {
            Visit::Damage(format!(
                "record at byte {pos} of its decompressed records: {reason}"
            ))
        };
        if data.len() - pos < RECORD_PREFIX {
            return Err(inner(format!(
                "{} bytes are left, too few for a record",
                data.len() - pos
            )));
        }
        let (op, len) = prefix(&data, pos);
        let body = body_range(pos, len, data.len()).ok_or_else(|| {
            inner(format!(
                "{} of {len} bytes: only {} are left",
                op_name(op),
                data.len() - pos - RECORD_PREFIX
            ))
        })?;
        let b = &data[body.clone()];
        let step = match op {
            OP_SCHEMA => links
                .schema(b)
                .map(|_| ControlFlow::Continue(()))
                .map_err(Visit::Damage),
            OP_CHANNEL => links
                .channel(b)
                .map(|_| ControlFlow::Continue(()))
                .map_err(Visit::Damage),
            OP_MESSAGE => links.message(b, visit),
            _ => Ok(ControlFlow::Continue(())),
        };
        match step {
            Ok(ControlFlow::Continue(())) => {}
            Err(Visit::Damage(r)) => return Err(inner(format!("{}: {r}", op_name(op)))),
            other => return other,
        }
        pos = body.end;
    }
    Ok(ControlFlow::Continue(()))
}

/// The zstd stream `src`, which must decode to exactly `size` bytes. The output grows with what
/// the stream holds, so a false size costs nothing before it is found out.
fn unzstd(src: &[u8], size: u64) -> Result<Vec<u8>, String> {
    let decoder =
        zstd::stream::read::Decoder::with_buffer(src).map_err(|e| format!("zstd: {e}"))?;
    let mut out = Vec::new();
    decoder
        .take(size)
        .read_to_end(&mut out)
        .map_err(|e| format!("zstd: {e}"))?;
    if out.len() as u64 != size {
        return Err(format!(
            "decompressed to {} bytes, the header says {size}",
            out.len()
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A file of `n` messages on one channel, written by the `mcap` crate with `opts`.
    fn file(opts: mcap::WriteOptions, n: u64) -> Vec<u8> {
        let mut w = opts
            .profile("ros2")
            .create(std::io::Cursor::new(Vec::new()))
            .unwrap();
        let s = w
            .add_schema("std_msgs/msg/Float64", "ros2msg", b"float64 data\n")
            .unwrap();
        let c = w.add_channel(s, "/x", "cdr", &BTreeMap::new()).unwrap();
        for i in 0..n {
            let h = mcap::records::MessageHeader {
                channel_id: c,
                sequence: i as u32,
                log_time: i,
                publish_time: i,
            };
            w.write_to_known_channel(&h, &i.to_le_bytes()).unwrap();
        }
        w.finish().unwrap();
        w.into_inner().into_inner()
    }

    fn times(bytes: &[u8]) -> Result<(Vec<u64>, Walk), TelemetryError> {
        let mut t = Vec::new();
        let walk = McapFile::open(bytes)?.walk(|m| {
            assert_eq!(m.channel.topic, "/x");
            assert_eq!(m.data, m.log_time.to_le_bytes());
            t.push(m.log_time);
            Ok(ControlFlow::Continue(()))
        })?;
        Ok((t, walk))
    }

    #[test]
    fn reads_zstd_plain_and_unchunked_files() {
        let all: Vec<u64> = (0..300).collect();
        for opts in [
            mcap::WriteOptions::new().chunk_size(Some(500)),
            mcap::WriteOptions::new().compression(None),
            mcap::WriteOptions::new().use_chunks(false),
        ] {
            let b = file(opts, 300);
            let (t, walk) = times(&b).unwrap();
            assert_eq!((t, walk.truncated), (all.clone(), None));
            // Cut at the end magic: every message, and the note says where.
            let (t, walk) = times(&b[..b.len() - 3]).unwrap();
            assert_eq!(t, all);
            let cut = walk.truncated.unwrap();
            assert_eq!(
                (cut.at_byte, cut.record_offset),
                ((b.len() - 3) as u64, (b.len() - 8) as u64)
            );
        }
        assert_eq!(
            McapFile::open(&file(mcap::WriteOptions::new(), 0))
                .unwrap()
                .profile,
            "ros2"
        );
    }

    #[test]
    fn damage_is_named_with_its_offset() {
        let b = file(mcap::WriteOptions::new().use_chunks(false), 3);
        let e = |b: &[u8]| times(b).unwrap_err().to_string();
        assert!(e(b"GIF89a..........").contains("not an MCAP file"));
        assert!(e(&b[..5]).contains("inside the magic"));
        assert!(e(&b[..20]).contains("inside the header record"));
        // A record length past the end magic of a whole file.
        let mut long = b.clone();
        let first = 8 + RECORD_PREFIX + u64::from_le_bytes(b[9..17].try_into().unwrap()) as usize;
        long[first + 1..first + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let msg = e(&long);
        assert!(
            msg.contains(&format!("byte {first}")) && msg.contains("before the end magic"),
            "{msg}"
        );
        // The chunk budget: a declared size of 2 GiB is refused before anything is decoded.
        let mut c = file(mcap::WriteOptions::new(), 3);
        let chunk = first + RECORD_PREFIX + 16;
        c[chunk..chunk + 8].copy_from_slice(&(2u64 << 30).to_le_bytes());
        let msg = e(&c);
        assert!(
            msg.contains("above the budget") && msg.contains(&format!("byte {first}")),
            "{msg}"
        );
        c[chunk..chunk + 8].copy_from_slice(&(1u64 << 29).to_le_bytes());
        assert!(e(&c).contains("largest expansion"), "{}", e(&c));
    }
}
