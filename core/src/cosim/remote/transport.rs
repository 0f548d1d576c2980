//! Where a structure server listens and how the two ends reach each other: `tcp://HOST:PORT` or
//! `unix:PATH` (book: remote.md#addresses).

use std::fmt;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A structure server's address.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Address {
    /// `tcp://HOST:PORT` (HOST a name, an IPv4 address or `[IPv6]`).
    Tcp(String),
    /// `unix:PATH`, a Unix domain socket.
    Unix(PathBuf),
}

impl Address {
    /// Reads `tcp://HOST:PORT` or `unix:PATH`; the error says what was expected.
    pub fn parse(text: &str) -> Result<Address, String> {
        if let Some(rest) = text.strip_prefix("tcp://") {
            let port_ok = rest
                .rsplit_once(':')
                .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
            if !port_ok {
                return Err(format!(
                    "`{text}`: expected tcp://HOST:PORT with a port from 0 to 65535, e.g. tcp://127.0.0.1:7870"
                ));
            }
            Ok(Address::Tcp(rest.to_string()))
        } else if let Some(path) = text.strip_prefix("unix:") {
            if path.is_empty() {
                return Err(format!(
                    "`{text}`: expected unix:PATH, e.g. unix:/tmp/percussim.sock"
                ));
            }
            Ok(Address::Unix(PathBuf::from(path)))
        } else {
            Err(format!(
                "`{text}`: expected tcp://HOST:PORT or unix:PATH (e.g. tcp://127.0.0.1:7870, unix:/tmp/percussim.sock)"
            ))
        }
    }

    /// Connects, trying every address a TCP host name resolves to, within `timeout` each.
    pub fn connect(&self, timeout: Duration) -> io::Result<Connection> {
        match self {
            Address::Tcp(host_port) => {
                let mut last =
                    io::Error::new(io::ErrorKind::NotFound, "the name resolves to no address");
                for addr in host_port.to_socket_addrs()? {
                    match TcpStream::connect_timeout(&addr, timeout) {
                        Ok(s) => {
                            s.set_nodelay(true)?;
                            return Ok(Connection::Tcp(s));
                        }
                        Err(e) => last = e,
                    }
                }
                Err(last)
            }
            Address::Unix(path) => Ok(Connection::Unix(UnixStream::connect(path)?)),
        }
    }
}

impl fmt::Display for Address {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Address::Tcp(a) => write!(f, "tcp://{a}"),
            Address::Unix(p) => write!(f, "unix:{}", p.display()),
        }
    }
}

/// One end of a connection.
#[derive(Debug)]
pub enum Connection {
    /// Over TCP (Nagle's algorithm off: every message leaves at once).
    Tcp(TcpStream),
    /// Over a Unix domain socket.
    Unix(UnixStream),
}

impl Connection {
    /// Sets how long a read or a write may wait before it fails (`None`: for ever).
    pub fn set_timeout(&self, timeout: Option<Duration>) -> io::Result<()> {
        match self {
            Connection::Tcp(s) => {
                s.set_read_timeout(timeout)?;
                s.set_write_timeout(timeout)
            }
            Connection::Unix(s) => {
                s.set_read_timeout(timeout)?;
                s.set_write_timeout(timeout)
            }
        }
    }

    /// Makes reads and writes return at once (`WouldBlock`) when they cannot go on, or wait again.
    pub fn set_nonblocking(&self, nonblocking: bool) -> io::Result<()> {
        match self {
            Connection::Tcp(s) => s.set_nonblocking(nonblocking),
            Connection::Unix(s) => s.set_nonblocking(nonblocking),
        }
    }

    /// The peer, for messages.
    pub fn peer(&self) -> String {
        match self {
            Connection::Tcp(s) => s
                .peer_addr()
                .map(|a| format!("tcp://{a}"))
                .unwrap_or_else(|_| "a TCP peer".into()),
            Connection::Unix(_) => "a local client (Unix socket)".into(),
        }
    }

    /// Closes both directions (the peer's next read ends).
    pub fn shutdown(&self) {
        let _ = match self {
            Connection::Tcp(s) => s.shutdown(std::net::Shutdown::Both),
            Connection::Unix(s) => s.shutdown(std::net::Shutdown::Both),
        };
    }
}

impl Read for &Connection {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Connection::Tcp(s) => (&*s).read(buf),
            Connection::Unix(s) => (&*s).read(buf),
        }
    }
}

impl Write for &Connection {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Connection::Tcp(s) => (&*s).write(buf),
            Connection::Unix(s) => (&*s).write(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Read for Connection {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Connection::Tcp(s) => s.read(buf),
            Connection::Unix(s) => s.read(buf),
        }
    }
}

impl Write for Connection {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Connection::Tcp(s) => s.write(buf),
            Connection::Unix(s) => s.write(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Connection::Tcp(s) => s.flush(),
            Connection::Unix(s) => s.flush(),
        }
    }
}

/// A bound server socket.
#[derive(Debug)]
pub enum Listener {
    /// TCP, with the address it is bound to.
    Tcp(TcpListener, SocketAddr),
    /// A Unix domain socket; its file is removed when the listener is dropped.
    Unix(UnixListener, PathBuf),
}

impl Listener {
    /// Binds to `address`. A Unix socket file left by a server that is gone is replaced; one
    /// that a live server answers on is not.
    pub fn bind(address: &Address) -> io::Result<Listener> {
        match address {
            Address::Tcp(host_port) => {
                let l = TcpListener::bind(host_port.as_str())?;
                let a = l.local_addr()?;
                Ok(Listener::Tcp(l, a))
            }
            Address::Unix(path) => {
                if path.exists() {
                    if UnixStream::connect(path).is_ok() {
                        return Err(io::Error::new(
                            io::ErrorKind::AddrInUse,
                            format!("a server already listens on unix:{}", path.display()),
                        ));
                    }
                    std::fs::remove_file(path)?;
                }
                Ok(Listener::Unix(UnixListener::bind(path)?, path.clone()))
            }
        }
    }

    /// The address clients reach it at (a TCP port 0 becomes the port the system chose).
    pub fn address(&self) -> Address {
        match self {
            Listener::Tcp(_, a) => Address::Tcp(a.to_string()),
            Listener::Unix(_, p) => Address::Unix(p.clone()),
        }
    }

    /// True unless this is TCP on an address other machines can reach (anything but loopback).
    pub fn is_local(&self) -> bool {
        match self {
            Listener::Tcp(_, a) => a.ip().is_loopback(),
            Listener::Unix(..) => true,
        }
    }

    /// Waits for the next client.
    pub fn accept(&self) -> io::Result<Connection> {
        match self {
            Listener::Tcp(l, _) => {
                let (s, _) = l.accept()?;
                s.set_nodelay(true)?;
                Ok(Connection::Tcp(s))
            }
            Listener::Unix(l, _) => Ok(Connection::Unix(l.accept()?.0)),
        }
    }

    /// The Unix socket's file, if any.
    pub fn socket_path(&self) -> Option<&Path> {
        match self {
            Listener::Unix(_, p) => Some(p),
            Listener::Tcp(..) => None,
        }
    }
}

impl Drop for Listener {
    fn drop(&mut self) {
        if let Listener::Unix(_, p) = self {
            let _ = std::fs::remove_file(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_parse_and_bad_ones_say_what_was_expected() {
        assert_eq!(
            Address::parse("tcp://127.0.0.1:7870").unwrap(),
            Address::Tcp("127.0.0.1:7870".into())
        );
        assert_eq!(
            Address::parse("unix:/tmp/x.sock").unwrap(),
            Address::Unix("/tmp/x.sock".into())
        );
        for bad in [
            "127.0.0.1:7870",
            "tcp://host",
            "tcp://:80",
            "tcp://h:99999",
            "unix:",
        ] {
            let e = Address::parse(bad).unwrap_err();
            assert!(e.contains("expected"), "{bad}: {e}");
        }
    }

    #[test]
    fn loopback_is_local_and_any_address_is_not() {
        let l = Listener::bind(&Address::parse("tcp://127.0.0.1:0").unwrap()).unwrap();
        assert!(l.is_local());
        let l = Listener::bind(&Address::parse("tcp://0.0.0.0:0").unwrap()).unwrap();
        assert!(!l.is_local());
    }
}
