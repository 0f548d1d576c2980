//! The frames of the coupling protocol (book: remote.md#frames): an 8-byte header — the body's
//! length (`u32`), the message type (`u16`), flags (`u16`, 0) — then the body; every number
//! little-endian, every string a `u16` byte count and UTF-8.

use std::io::{self, Read, Write};
use std::time::Duration;

use super::transport::Connection;

/// Bytes of a frame header.
pub const HEADER_BYTES: usize = 8;
/// The largest body a peer may announce; a larger one is refused before anything is allocated.
pub const MAX_BODY_BYTES: usize = 64 << 20;

/// The message types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum MessageType {
    /// Client → server: protocol version, token, run and coupling layout.
    Hello = 1,
    /// Server → client: the layout is accepted; the structure's step and sub-steps.
    Welcome = 2,
    /// Either way: the connection is refused, with the reason.
    Refuse = 3,
    /// Client → server: the network's numbers of one or more steps.
    Steps = 4,
    /// Server → client: the structure's answers of one or more steps.
    Results = 5,
    /// Either way: the sender failed at a time, with the reason; the run ends.
    Fail = 6,
    /// Client → server: the run ended at a time, with its status.
    Finish = 7,
    /// Server → client: what the structure side did (audits, timings, files).
    Report = 8,
}

impl MessageType {
    fn from_u16(v: u16) -> Option<MessageType> {
        Some(match v {
            1 => MessageType::Hello,
            2 => MessageType::Welcome,
            3 => MessageType::Refuse,
            4 => MessageType::Steps,
            5 => MessageType::Results,
            6 => MessageType::Fail,
            7 => MessageType::Finish,
            8 => MessageType::Report,
            _ => return None,
        })
    }
}

/// What went wrong on a connection (the caller adds the peer and the time).
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The peer closed the connection (or its process is gone).
    #[error("closed the connection")]
    Closed,
    /// Nothing arrived within the timeout.
    #[error("sent nothing for {0:.1} s (timeout)")]
    Timeout(f64),
    /// The connection ended inside a frame.
    #[error("sent a truncated message: {got} of {expected} bytes, then the connection ended")]
    Truncated {
        /// Bytes that arrived.
        got: usize,
        /// Bytes the frame needed.
        expected: usize,
    },
    /// Bytes that are not a frame of this protocol, or a body that does not parse.
    #[error("sent garbage: {0}")]
    Garbage(String),
    /// The socket failed otherwise.
    #[error("connection failed: {0}")]
    Io(io::Error),
}

fn io_error(e: io::Error, timeout: Option<Duration>) -> LinkError {
    match e.kind() {
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut => {
            LinkError::Timeout(timeout.map_or(0.0, |t| t.as_secs_f64()))
        }
        io::ErrorKind::UnexpectedEof
        | io::ErrorKind::ConnectionReset
        | io::ErrorKind::ConnectionAborted
        | io::ErrorKind::BrokenPipe => LinkError::Closed,
        _ => LinkError::Io(e),
    }
}

/// A frame being written into a reused buffer.
pub struct FrameWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> FrameWriter<'a> {
    /// A writer that appends to `buf`.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        FrameWriter { buf }
    }
    /// Appends a byte.
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }
    /// Appends a `u16`.
    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends a `u32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends a `u64`.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends an `f64` (its IEEE 754 bits).
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends `f64`s.
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
        self
    }
    /// Appends raw bytes.
    pub fn bytes(&mut self, v: &[u8]) -> &mut Self {
        self.buf.extend_from_slice(v);
        self
    }
    /// Appends a string (at most 65 535 bytes; a longer one is cut at a character boundary).
    pub fn str(&mut self, s: &str) -> &mut Self {
        let mut end = s.len().min(u16::MAX as usize);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        self.u16(end as u16);
        self.buf.extend_from_slice(&s.as_bytes()[..end]);
        self
    }
}

/// Reads the fields of a body, every read checked against its end.
pub struct BodyReader<'a> {
    body: &'a [u8],
    at: usize,
    what: &'static str,
}

impl<'a> BodyReader<'a> {
    /// Reads `body` of a message called `what` (in errors).
    pub fn new(body: &'a [u8], what: &'static str) -> Self {
        BodyReader { body, at: 0, what }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], LinkError> {
        if self.body.len() - self.at < n {
            return Err(LinkError::Garbage(format!(
                "a {} message ends after {} bytes, inside a field that needs {} more",
                self.what,
                self.body.len(),
                n - (self.body.len() - self.at)
            )));
        }
        let s = &self.body[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    /// A byte.
    pub fn u8(&mut self) -> Result<u8, LinkError> {
        Ok(self.take(1)?[0])
    }
    /// A `u16`.
    pub fn u16(&mut self) -> Result<u16, LinkError> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().unwrap_or_default(),
        ))
    }
    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, LinkError> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or_default(),
        ))
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, LinkError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or_default(),
        ))
    }
    /// An `f64`.
    pub fn f64(&mut self) -> Result<f64, LinkError> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or_default(),
        ))
    }
    /// `out.len()` `f64`s.
    pub fn f64s(&mut self, out: &mut [f64]) -> Result<(), LinkError> {
        let bytes = self.take(8 * out.len())?;
        for (x, b) in out.iter_mut().zip(bytes.chunks_exact(8)) {
            *x = f64::from_le_bytes(b.try_into().unwrap_or_default());
        }
        Ok(())
    }
    /// `n` raw bytes.
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], LinkError> {
        self.take(n)
    }
    /// A string.
    pub fn str(&mut self) -> Result<String, LinkError> {
        let n = self.u16()? as usize;
        let b = self.take(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| {
            LinkError::Garbage(format!(
                "a {} message holds a string that is not UTF-8",
                self.what
            ))
        })
    }
    /// Fails unless the whole body was read.
    pub fn end(&self) -> Result<(), LinkError> {
        if self.at != self.body.len() {
            return Err(LinkError::Garbage(format!(
                "a {} message has {} bytes after its last field",
                self.what,
                self.body.len() - self.at
            )));
        }
        Ok(())
    }
}

/// Counters of a connection, for the run's summary.
#[derive(Clone, Copy, Debug, Default)]
pub struct LinkCounters {
    /// Messages sent.
    pub messages_sent: u64,
    /// Messages received.
    pub messages_received: u64,
    /// Bytes sent (headers included).
    pub bytes_sent: u64,
    /// Bytes received (headers included).
    pub bytes_received: u64,
}

/// How long a read or write that finds nothing to do keeps asking before it sleeps in the
/// kernel. A process woken from its sleep by the peer's message takes tens of microseconds on a
/// virtual machine, as long as several network steps; asking again for this long catches an
/// answer that is on its way at the cost of one core's time, and a peer on another machine
/// (whose answers take longer) costs no more than this per message.
pub const SPIN_BEFORE_SLEEP: Duration = Duration::from_micros(200);

/// A connection that sends and receives whole frames through buffers that are reused (no
/// allocation once they have grown to the run's message size). Received bytes are read as
/// they come, several frames in one system call where they have arrived; a read that finds
/// nothing asks again for [`SPIN_BEFORE_SLEEP`] before it waits in the kernel, at most the
/// timeout.
pub struct FrameIo {
    conn: Connection,
    out: Vec<u8>,
    /// Bytes received: `rx[rx_start..rx_end]` are not yet taken.
    rx: Vec<u8>,
    rx_start: usize,
    rx_end: usize,
    timeout: Option<Duration>,
    /// What went over the wire so far.
    pub counters: LinkCounters,
}

impl FrameIo {
    /// Frames over `conn`, each read or write waiting at most `timeout`.
    pub fn new(conn: Connection, timeout: Option<Duration>) -> io::Result<Self> {
        conn.set_timeout(timeout)?;
        conn.set_nonblocking(true)?;
        Ok(FrameIo {
            conn,
            out: Vec::with_capacity(4096),
            rx: vec![0; 64 << 10],
            rx_start: 0,
            rx_end: 0,
            timeout,
            counters: LinkCounters::default(),
        })
    }

    /// Changes the timeout of every later read and write.
    pub fn set_timeout(&mut self, timeout: Option<Duration>) -> io::Result<()> {
        self.timeout = timeout;
        self.conn.set_timeout(timeout)
    }

    /// The connection.
    pub fn connection(&self) -> &Connection {
        &self.conn
    }

    /// Writes one frame of type `t` whose body `body` writes, in one system call where the
    /// socket takes it whole.
    pub fn send(
        &mut self,
        t: MessageType,
        body: impl FnOnce(&mut FrameWriter<'_>),
    ) -> Result<(), LinkError> {
        self.out.clear();
        self.out.extend_from_slice(&[0; HEADER_BYTES]);
        body(&mut FrameWriter { buf: &mut self.out });
        let len = (self.out.len() - HEADER_BYTES) as u32;
        self.out[0..4].copy_from_slice(&len.to_le_bytes());
        self.out[4..6].copy_from_slice(&(t as u16).to_le_bytes());
        let mut done = 0;
        while done < self.out.len() {
            match self.conn.write(&self.out[done..]) {
                Ok(0) => return Err(LinkError::Closed),
                Ok(n) => done += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    // The peer's buffer is full: wait, at most the timeout, in the kernel.
                    let n = blocking(&self.conn, |mut c| c.write(&self.out[done..]))
                        .map_err(|e| io_error(e, self.timeout))?;
                    if n == 0 {
                        return Err(LinkError::Closed);
                    }
                    done += n;
                }
                Err(e) => return Err(io_error(e, self.timeout)),
            }
        }
        self.counters.messages_sent += 1;
        self.counters.bytes_sent += self.out.len() as u64;
        Ok(())
    }

    /// Reads one frame: its type and body. A type this protocol does not have, a body longer
    /// than [`MAX_BODY_BYTES`], or set flags are garbage; an end inside the frame is truncation.
    pub fn recv(&mut self) -> Result<(MessageType, &[u8]), LinkError> {
        let got = self.fill(HEADER_BYTES)?;
        if got == 0 {
            return Err(LinkError::Closed);
        }
        if got < HEADER_BYTES {
            return Err(LinkError::Truncated {
                got,
                expected: HEADER_BYTES,
            });
        }
        let h = &self.rx[self.rx_start..self.rx_start + HEADER_BYTES];
        let len = u32::from_le_bytes([h[0], h[1], h[2], h[3]]) as usize;
        let raw_type = u16::from_le_bytes([h[4], h[5]]);
        let flags = u16::from_le_bytes([h[6], h[7]]);
        let Some(t) = MessageType::from_u16(raw_type) else {
            return Err(LinkError::Garbage(format!(
                "a frame of type {raw_type:#06x}, which this protocol does not have (the first bytes: {})",
                hex(h)
            )));
        };
        if flags != 0 || len > MAX_BODY_BYTES {
            return Err(LinkError::Garbage(format!(
                "a {t:?} frame with flags {flags:#06x} and a body of {len} bytes (flags must be 0, the body at most {MAX_BODY_BYTES})"
            )));
        }
        let got = self.fill(HEADER_BYTES + len)?;
        if got < HEADER_BYTES + len {
            return Err(LinkError::Truncated {
                got,
                expected: HEADER_BYTES + len,
            });
        }
        let body = self.rx_start + HEADER_BYTES..self.rx_start + HEADER_BYTES + len;
        self.rx_start = body.end;
        self.counters.messages_received += 1;
        self.counters.bytes_received += (HEADER_BYTES + len) as u64;
        Ok((t, &self.rx[body]))
    }

    /// Reads until `need` bytes are waiting (`need` at most a header and [`MAX_BODY_BYTES`],
    /// which the caller has checked) or the stream ends; the bytes waiting.
    fn fill(&mut self, need: usize) -> Result<usize, LinkError> {
        if self.rx_end - self.rx_start >= need {
            return Ok(self.rx_end - self.rx_start);
        }
        if self.rx_start + need > self.rx.len() {
            // Move what waits to the front, and grow the buffer to a frame larger than any yet.
            self.rx.copy_within(self.rx_start..self.rx_end, 0);
            self.rx_end -= self.rx_start;
            self.rx_start = 0;
            if need > self.rx.len() {
                self.rx.resize(need, 0);
            }
        }
        let mut asked_since: Option<std::time::Instant> = None;
        while self.rx_end - self.rx_start < need {
            match self.conn.read(&mut self.rx[self.rx_end..]) {
                Ok(0) => break,
                Ok(n) => self.rx_end += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    let since = *asked_since.get_or_insert_with(std::time::Instant::now);
                    if since.elapsed() < SPIN_BEFORE_SLEEP {
                        std::hint::spin_loop();
                        continue;
                    }
                    let (conn, rx, end) = (&self.conn, &mut self.rx, self.rx_end);
                    let n = blocking(conn, |mut c| c.read(&mut rx[end..]))
                        .map_err(|e| io_error(e, self.timeout))?;
                    if n == 0 {
                        break;
                    }
                    self.rx_end += n;
                    asked_since = None;
                }
                Err(e) => return Err(io_error(e, self.timeout)),
            }
        }
        Ok(self.rx_end - self.rx_start)
    }
}

/// Runs `op` on `conn` in blocking mode (its timeout applies), then makes it non-blocking again.
fn blocking<T>(
    conn: &Connection,
    mut op: impl FnMut(&Connection) -> io::Result<T>,
) -> io::Result<T> {
    conn.set_nonblocking(false)?;
    let result = loop {
        match op(conn) {
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            r => break r,
        }
    };
    conn.set_nonblocking(true)?;
    result
}

fn hex(b: &[u8]) -> String {
    b.iter()
        .map(|x| format!("{x:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cosim::remote::transport::{Address, Listener};

    fn pair() -> (FrameIo, Connection) {
        let l = Listener::bind(&Address::parse("tcp://127.0.0.1:0").unwrap()).unwrap();
        let a = l.address();
        let c = a.connect(Duration::from_secs(2)).unwrap();
        let s = l.accept().unwrap();
        (
            FrameIo::new(c, Some(Duration::from_millis(500))).unwrap(),
            s,
        )
    }

    #[test]
    fn a_frame_round_trips_bit_for_bit() {
        let (mut a, s) = pair();
        let mut b = FrameIo::new(s, Some(Duration::from_secs(2))).unwrap();
        let values = [f64::MIN_POSITIVE, -0.0, 1.0 / 3.0, f64::NAN];
        a.send(MessageType::Steps, |w| {
            w.u64(7).str("ä·x").f64s(&values);
        })
        .unwrap();
        let (t, body) = b.recv().unwrap();
        assert_eq!(t, MessageType::Steps);
        let mut r = BodyReader::new(body, "Steps");
        assert_eq!(r.u64().unwrap(), 7);
        assert_eq!(r.str().unwrap(), "ä·x");
        let mut back = [0.0; 4];
        r.f64s(&mut back).unwrap();
        r.end().unwrap();
        for (x, y) in values.iter().zip(back) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(a.counters.bytes_sent, b.counters.bytes_received);
    }

    #[test]
    fn garbage_truncation_silence_and_a_closed_peer_are_told_apart() {
        // A type the protocol does not have.
        let (mut a, mut s) = pair();
        s.write_all(b"GET / HTTP/1.1\r\n").unwrap();
        assert!(matches!(a.recv(), Err(LinkError::Garbage(m)) if m.contains("does not have")));
        // A body longer than the limit: refused before allocating.
        let (mut a, mut s) = pair();
        s.write_all(&[0xff, 0xff, 0xff, 0xff, 5, 0, 0, 0]).unwrap();
        assert!(matches!(a.recv(), Err(LinkError::Garbage(m)) if m.contains("at most")));
        // A frame cut short.
        let (mut a, mut s) = pair();
        s.write_all(&[16, 0, 0, 0, 5, 0, 0, 0, 1, 2, 3]).unwrap();
        drop(s);
        assert!(matches!(
            a.recv(),
            Err(LinkError::Truncated {
                got: 11,
                expected: 24
            })
        ));
        // Silence: the timeout (0.5 s here).
        let (mut a, _s) = pair();
        assert!(matches!(a.recv(), Err(LinkError::Timeout(t)) if (t - 0.5).abs() < 1e-9));
        // A peer that is gone.
        let (mut a, s) = pair();
        drop(s);
        assert!(matches!(a.recv(), Err(LinkError::Closed)));
    }

    #[test]
    fn a_short_body_is_garbage_not_a_panic() {
        let body = [1u8, 2, 3];
        let mut r = BodyReader::new(&body, "Results");
        assert!(r.u16().is_ok());
        assert!(matches!(r.u64(), Err(LinkError::Garbage(m)) if m.contains("Results")));
    }
}
