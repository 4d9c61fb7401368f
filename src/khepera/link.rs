//! The byte link to a robot: a serial port (a real UART or a pty), or a TCP socket (the fake
//! robot's TCP side, or a serial-to-TCP bridge).
//!
//! The driver needs only three things from a link, and each backend has its own pitfalls,
//! which this module hides: a read bounded by a timeout (serialport reports a timeout as
//! `Err(TimedOut)`, a socket as `WouldBlock` or `TimedOut`, and a socket's `Ok(0)` is the end
//! of the stream), a complete write, and a second handle that can write `D,0,0` from a panic
//! hook without going through the driver.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use serialport::SerialPort;

use super::protocol::StopBits;

/// How long a write may block. Commands are at most a few hundred bytes; a write that takes
/// longer means the other side stopped reading (or there is flow control on the port).
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

/// A byte link to a robot.
pub trait Link: Send {
    /// Read what arrives within `timeout` into `buf`: `Ok(0)` means nothing arrived. A hang-up
    /// (the pty's other side closed, the socket reached its end) is an error
    /// ([`io::ErrorKind::BrokenPipe`] or [`io::ErrorKind::UnexpectedEof`]).
    fn read_within(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;

    /// Write all of `bytes`.
    fn write_all_bytes(&mut self, bytes: &[u8]) -> io::Result<()>;

    /// An independent handle that can write to the same link (for an emergency stop from a
    /// panic hook or a signal handler, where the driver itself may be mid-transaction).
    fn writer(&self) -> io::Result<Box<dyn Write + Send>>;
}

/// Retry `read` until it returns data, a real error or the deadline passes; a signal (EINTR,
/// e.g. Ctrl-C arriving during serialport's `ppoll`) is not an error. `read` gets the time
/// left, which is zero for a zero `timeout`: "is anything pending?", without waiting.
fn read_until_deadline(
    buf: &mut [u8],
    timeout: Duration,
    mut read: impl FnMut(&mut [u8], Duration) -> io::Result<usize>,
) -> io::Result<Option<usize>> {
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match read(buf, left) {
            Ok(n) => return Ok(Some(n)),
            Err(e) if e.kind() == io::ErrorKind::Interrupted && !left.is_zero() => continue,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
                ) =>
            {
                return Ok(None);
            }
            Err(e) => return Err(e),
        }
    }
}

/// Write everything, retrying after signals.
fn write_all_retrying(w: &mut dyn Write, mut bytes: &[u8]) -> io::Result<()> {
    while !bytes.is_empty() {
        match w.write(bytes) {
            Ok(0) => return Err(io::Error::new(io::ErrorKind::WriteZero, "the link accepted no bytes")),
            Ok(n) => bytes = &bytes[n..],
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// A serial port opened with serialport (raw, exclusive: TIOCEXCL plus `flock`).
pub struct SerialLink {
    port: Box<dyn SerialPort>,
}

impl std::fmt::Debug for SerialLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialLink").field("port", &self.port.name()).finish()
    }
}

/// Why a serial port could not be opened, each with what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// No such device file.
    #[error("serial port {port} does not exist: check the path and that the cable or USB adapter is plugged in")]
    Missing {
        /// The path.
        port: String,
    },
    /// The device file exists but this user may not open it.
    #[error(
        "permission denied opening {port}: add your user to the group owning it (usually dialout: \
         `sudo usermod -aG dialout $USER`, then log out and in again)"
    )]
    PermissionDenied {
        /// The path.
        port: String,
    },
    /// Another program holds the port (serialport opens exclusively: TIOCEXCL and `flock`).
    #[error(
        "serial port {port} is busy: another program has it open (another yaks-rs drive, a terminal \
         program such as minicom or screen, ModemManager); close it and try again"
    )]
    Busy {
        /// The path.
        port: String,
    },
    /// The path is not a terminal device.
    #[error("{port} is not a serial port ({detail})")]
    NotASerialPort {
        /// The path.
        port: String,
        /// What the OS said.
        detail: String,
    },
    /// The port would not take the line settings.
    #[error("cannot configure {port} for {baud} baud: {detail}")]
    Settings {
        /// The path.
        port: String,
        /// The baud rate asked for.
        baud: u32,
        /// What the OS said.
        detail: String,
    },
    /// A TCP address that could not be reached.
    #[error("cannot connect to {address}: {source}")]
    Tcp {
        /// `HOST:PORT`.
        address: String,
        /// The socket error.
        source: io::Error,
    },
    /// Anything else.
    #[error("cannot open {port}: {detail}")]
    Other {
        /// The path.
        port: String,
        /// What the OS said.
        detail: String,
    },
}

impl OpenError {
    /// Classify serialport's error for `port` (the error kinds are coarse: EBUSY from TIOCEXCL
    /// and a held `flock` both come back as `NoDevice`, a missing file as `Io(NotFound)`).
    pub fn from_serialport(port: &str, baud: u32, e: &serialport::Error) -> Self {
        let port = port.to_string();
        let detail = e.to_string();
        match e.kind() {
            serialport::ErrorKind::Io(io::ErrorKind::NotFound) => Self::Missing { port },
            serialport::ErrorKind::Io(io::ErrorKind::PermissionDenied) => Self::PermissionDenied { port },
            // EBUSY from TIOCEXCL, or the exclusive `flock` held by another process.
            serialport::ErrorKind::NoDevice => Self::Busy { port },
            serialport::ErrorKind::InvalidInput => Self::Settings { port, baud, detail },
            _ if detail.contains("Inappropriate ioctl") || detail.contains("Not a typewriter") => {
                Self::NotASerialPort { port, detail }
            }
            _ if detail.contains("Settings did not apply") || detail.contains("baud") => {
                Self::Settings { port, baud, detail }
            }
            _ => Self::Other { port, detail },
        }
    }
}

impl SerialLink {
    /// Open `path` raw at `baud`, 8 data bits, `stop_bits`, no parity, no flow control.
    pub fn open(path: &str, baud: u32, stop_bits: StopBits) -> Result<Self, OpenError> {
        if !std::path::Path::new(path).exists() {
            return Err(OpenError::Missing { port: path.to_string() });
        }
        let stop = match stop_bits {
            StopBits::One => serialport::StopBits::One,
            StopBits::Two => serialport::StopBits::Two,
        };
        let port = serialport::new(path, baud)
            .data_bits(serialport::DataBits::Eight)
            .stop_bits(stop)
            .parity(serialport::Parity::None)
            .flow_control(serialport::FlowControl::None)
            .timeout(WRITE_TIMEOUT)
            .open()
            .map_err(|e| OpenError::from_serialport(path, baud, &e))?;
        Ok(Self { port })
    }

    /// Wrap a port opened elsewhere.
    pub fn from_port(port: Box<dyn SerialPort>) -> Self {
        Self { port }
    }
}

impl Link for SerialLink {
    fn read_within(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let port = &mut self.port;
        let got = read_until_deadline(buf, timeout, |buf, left| {
            port.set_timeout(left).map_err(io::Error::from)?;
            port.read(buf)
        });
        // Writes use the port's timeout too: put the write bound back.
        self.port.set_timeout(WRITE_TIMEOUT).map_err(io::Error::from)?;
        Ok(got?.unwrap_or(0))
    }

    fn write_all_bytes(&mut self, bytes: &[u8]) -> io::Result<()> {
        write_all_retrying(&mut self.port, bytes)
    }

    fn writer(&self) -> io::Result<Box<dyn Write + Send>> {
        Ok(Box::new(self.port.try_clone().map_err(io::Error::from)?))
    }
}

/// A TCP connection speaking the serial protocol (the fake robot's `--tcp` side).
#[derive(Debug)]
pub struct TcpLink {
    stream: TcpStream,
}

impl TcpLink {
    /// Connect to `address` (`HOST:PORT`) within a few seconds.
    pub fn connect(address: &str) -> Result<Self, OpenError> {
        use std::net::ToSocketAddrs;
        let fail = |source| OpenError::Tcp { address: address.to_string(), source };
        let mut last = io::Error::new(io::ErrorKind::NotFound, "the address resolves to nothing");
        for addr in address.to_socket_addrs().map_err(fail)? {
            match TcpStream::connect_timeout(&addr, Duration::from_secs(3)) {
                Ok(stream) => {
                    // Commands are tiny: send each at once rather than wait for more.
                    stream.set_nodelay(true).map_err(fail)?;
                    stream.set_write_timeout(Some(WRITE_TIMEOUT)).map_err(fail)?;
                    return Ok(Self { stream });
                }
                Err(e) => last = e,
            }
        }
        Err(fail(last))
    }
}

impl Link for TcpLink {
    fn read_within(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let stream = &mut self.stream;
        let got = read_until_deadline(buf, timeout, |buf, left| {
            // A socket refuses a zero read timeout: poll without waiting in non-blocking mode.
            stream.set_nonblocking(left.is_zero())?;
            if !left.is_zero() {
                stream.set_read_timeout(Some(left))?;
            }
            let n = stream.read(buf);
            stream.set_nonblocking(false)?;
            match n? {
                0 => Err(io::Error::new(io::ErrorKind::UnexpectedEof, "the robot closed the connection")),
                n => Ok(n),
            }
        })?;
        Ok(got.unwrap_or(0))
    }

    fn write_all_bytes(&mut self, bytes: &[u8]) -> io::Result<()> {
        write_all_retrying(&mut self.stream, bytes)
    }

    fn writer(&self) -> io::Result<Box<dyn Write + Send>> {
        Ok(Box::new(self.stream.try_clone()?))
    }
}
