//! The child process of an external controller: spawned in a process group of its own, with its
//! stdin and stdout on one Unix stream socket (so that reads and writes can time out), its stderr
//! on a pipe drained by a thread into a bounded tail. Ending it ends the whole group (the child
//! and anything it started), then reaps the child; so on drop.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::os::fd::{AsRawFd, OwnedFd};
use std::os::unix::net::UnixStream;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Bytes of the child's stderr kept for error messages.
pub const STDERR_TAIL_BYTES: usize = 4096;
/// How long a closing child may take to exit on its own before it is killed.
const EXIT_GRACE: Duration = Duration::from_millis(300);
/// How long to wait for the rest of the child's stderr once it is gone.
const STDERR_DRAIN: Duration = Duration::from_millis(500);

/// Why a read of one line failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum ReadError {
    /// No complete line within the timeout.
    Timeout,
    /// The child closed its stdout (it exited, most likely).
    Closed,
    /// Any other I/O error.
    Io(std::io::Error),
}

/// A running child.
pub struct ChildProcess {
    child: Child,
    writer: UnixStream,
    reader: BufReader<UnixStream>,
    tail: Arc<Mutex<VecDeque<u8>>>,
    stderr_done: Option<Receiver<()>>,
    stderr_thread: Option<JoinHandle<()>>,
    timeout: Duration,
    /// The child's exit status once it is reaped (after its group was ended).
    reaped: Option<ExitStatus>,
}

impl std::fmt::Debug for ChildProcess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChildProcess")
            .field("pid", &self.child.id())
            .finish_non_exhaustive()
    }
}

impl ChildProcess {
    /// Spawns `command[0]` with the arguments `command[1..]` in `working_dir` (the current one
    /// when None).
    pub fn spawn(command: &[String], working_dir: Option<&Path>, timeout: Duration) -> std::io::Result<Self> {
        let (ours, theirs) = UnixStream::pair()?;
        let theirs_out = theirs.try_clone()?;
        let mut child = {
            let mut cmd = Command::new(&command[0]);
            cmd.args(&command[1..])
                .stdin(Stdio::from(OwnedFd::from(theirs)))
                .stdout(Stdio::from(OwnedFd::from(theirs_out)))
                .stderr(Stdio::piped())
                // Its own group (id = its pid), so that what it starts is ended with it.
                .process_group(0);
            if let Some(dir) = working_dir {
                cmd.current_dir(dir);
            }
            cmd.spawn()?
            // `cmd` (holding our copies of the child's ends) is dropped here, so that the
            // socket reads end when the child exits.
        };
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(STDERR_TAIL_BYTES)));
        let (done_tx, done_rx) = channel();
        let stderr = child.stderr.take().expect("stderr is piped");
        let sink = Arc::clone(&tail);
        let thread = std::thread::Builder::new()
            .name("external-stderr".into())
            .spawn(move || {
                drain_into_tail(stderr, &sink);
                let _ = done_tx.send(());
            });
        let thread = match thread {
            Ok(t) => t,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(e);
            }
        };
        let reader = BufReader::with_capacity(64 * 1024, ours.try_clone()?);
        ours.set_read_timeout(Some(timeout))?;
        ours.set_write_timeout(Some(timeout))?;
        Ok(Self {
            child,
            writer: ours,
            reader,
            tail,
            stderr_done: Some(done_rx),
            stderr_thread: Some(thread),
            timeout,
            reaped: None,
        })
    }

    /// The child's process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// Sets the timeout of later reads and writes.
    pub fn set_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        self.timeout = timeout;
        self.writer.set_read_timeout(Some(timeout))?;
        self.writer.set_write_timeout(Some(timeout))
    }

    /// Writes `bytes` whole to the child's stdin within the timeout (a child that stops reading
    /// fills the socket's buffer; the write then fails with [`ErrorKind::TimedOut`]).
    ///
    /// The deadline is for the whole of `bytes` (a large camera frame's line included): a write
    /// that waited part of it waits only for the rest.
    pub fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        if bytes.is_empty() {
            return Ok(());
        }
        let start = Instant::now();
        let mut rest = bytes;
        let mut shortened = false;
        let result = loop {
            // A write that blocks until the timeout returns what it wrote (a partial write) or,
            // when it wrote nothing, WouldBlock: either way the next one waits only for the rest
            // of the time. A whole write at once (every step line) costs no more system calls.
            let waited = match self.writer.write(rest) {
                Ok(0) => break Err(ErrorKind::WriteZero.into()),
                Ok(n) => {
                    rest = &rest[n..];
                    if rest.is_empty() {
                        break Ok(());
                    }
                    true
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => false,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => true,
                Err(e) => break Err(e),
            };
            if waited {
                let elapsed = start.elapsed();
                if elapsed >= self.timeout {
                    break Err(ErrorKind::TimedOut.into());
                }
                if let Err(e) = self.writer.set_write_timeout(Some(self.timeout - elapsed)) {
                    break Err(e);
                }
                shortened = true;
            }
        };
        if shortened {
            self.writer.set_write_timeout(Some(self.timeout))?;
        }
        result
    }

    /// The start of what the child has written and nobody asked for yet (empty when nothing
    /// is waiting): in lock step, nothing may be waiting between an answer and the next step.
    /// Does not block; an end of stream is not data.
    pub fn unread(&mut self) -> Result<&[u8], ReadError> {
        if self.reader.buffer().is_empty() {
            let mut fd = libc::pollfd {
                fd: self.writer.as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one valid pollfd, a zero timeout.
            let ready = unsafe { libc::poll(&mut fd, 1, 0) };
            if ready <= 0 || fd.revents & libc::POLLIN == 0 {
                return Ok(&[]);
            }
            // Readable: data, or the end of the stream (then the buffer stays empty). It does not
            // block.
            match self.reader.fill_buf() {
                Ok(_) => {}
                Err(e) if e.kind() == ErrorKind::ConnectionReset => return Ok(&[]),
                Err(e) => return Err(ReadError::Io(e)),
            }
        }
        Ok(self.reader.buffer())
    }

    /// Reads one line (with its newline) into `line`, cleared first, within the timeout.
    pub fn read_line(&mut self, line: &mut Vec<u8>) -> Result<(), ReadError> {
        line.clear();
        let start = Instant::now();
        let mut shortened = false;
        let result = loop {
            match self.reader.read_until(b'\n', line) {
                // `read_until` stops at the newline or at the end of the stream.
                Ok(_) if line.last() == Some(&b'\n') => break Ok(()),
                Ok(_) => break Err(ReadError::Closed),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    let elapsed = start.elapsed();
                    if elapsed >= self.timeout {
                        break Err(ReadError::Timeout);
                    }
                    // Part of a line arrived: wait only for the rest of the time.
                    if let Err(e) = self.writer.set_read_timeout(Some(self.timeout - elapsed)) {
                        break Err(ReadError::Io(e));
                    }
                    shortened = true;
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                // The child went away with our last message unread.
                Err(e) if e.kind() == ErrorKind::ConnectionReset => break Err(ReadError::Closed),
                Err(e) => break Err(ReadError::Io(e)),
            }
        };
        if shortened {
            self.writer
                .set_read_timeout(Some(self.timeout))
                .map_err(ReadError::Io)?;
        }
        result
    }

    /// Ends the child: closes its stdin, gives it [`EXIT_GRACE`] to exit, then kills its whole
    /// process group (the child if it is still running, and whatever it started); reaps it and
    /// waits a little for the rest of its stderr. Returns its exit status when known.
    pub fn finish(&mut self) -> Option<ExitStatus> {
        let _ = self.writer.shutdown(std::net::Shutdown::Both);
        let deadline = Instant::now() + EXIT_GRACE;
        // The child is waited for without being reaped: its pid, the group's id, stays reserved
        // until the group is killed, so the signal cannot reach an unrelated process.
        while self.reaped.is_none() && Instant::now() < deadline && !self.exited_unreaped() {
            std::thread::sleep(Duration::from_millis(2));
        }
        if self.reaped.is_none() {
            self.kill_group();
        }
        let status = match self.reaped {
            Some(s) => Some(s),
            None => self.child.wait().ok(),
        };
        self.reaped = status;
        if let Some(rx) = self.stderr_done.take() {
            match rx.recv_timeout(STDERR_DRAIN) {
                Ok(()) | Err(RecvTimeoutError::Disconnected) => {
                    if let Some(t) = self.stderr_thread.take() {
                        let _ = t.join();
                    }
                }
                // A grandchild still holds stderr open: leave the thread to end with it.
                Err(RecvTimeoutError::Timeout) => drop(self.stderr_thread.take()),
            }
        }
        status
    }

    /// Kills the child's group at once (a timed-out child gets no grace), then
    /// [`ChildProcess::finish`].
    pub fn kill(&mut self) -> Option<ExitStatus> {
        if self.reaped.is_none() {
            self.kill_group();
        }
        self.finish()
    }

    /// SIGKILL to the child's process group (its id is the child's pid, not yet reaped).
    fn kill_group(&mut self) {
        let Ok(pgid) = libc::pid_t::try_from(self.child.id()) else {
            let _ = self.child.kill();
            return;
        };
        // SAFETY: killpg has no memory effects; the group is the child's own (process_group(0)),
        // and the child is not reaped yet, so the id is still the group's.
        if unsafe { libc::killpg(pgid, libc::SIGKILL) } != 0 {
            let _ = self.child.kill();
        }
    }

    /// Has the child exited (it is left unreaped, a zombie)?
    fn exited_unreaped(&self) -> bool {
        let pid = self.child.id() as libc::id_t;
        // SAFETY: a zeroed siginfo_t is valid for waitid to fill.
        let mut info: libc::siginfo_t = unsafe { std::mem::zeroed() };
        // SAFETY: waitid on our own child with WNOWAIT only reports, it reaps nothing.
        let r = unsafe {
            libc::waitid(
                libc::P_PID,
                pid,
                &mut info,
                libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
            )
        };
        // SAFETY: si_pid is the field waitid sets (0 when no child changed state).
        r == 0 && unsafe { info.si_pid() } != 0
    }

    /// Has the child exited? Its status if so (the group ended and the child reaped).
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.reaped.is_none() && self.exited_unreaped() {
            self.kill_group();
            self.reaped = self.child.wait().ok();
        }
        self.reaped
    }

    /// The last [`STDERR_TAIL_BYTES`] of the child's stderr, lossily decoded.
    pub fn stderr_tail(&self) -> String {
        let tail = self.tail.lock().unwrap_or_else(|p| p.into_inner());
        let (a, b) = tail.as_slices();
        let mut bytes = Vec::with_capacity(a.len() + b.len());
        bytes.extend_from_slice(a);
        bytes.extend_from_slice(b);
        String::from_utf8_lossy(&bytes).trim_end().to_string()
    }
}

impl Drop for ChildProcess {
    fn drop(&mut self) {
        if self.stderr_done.is_some() || self.exited().is_none() {
            self.finish();
        }
    }
}

fn drain_into_tail(mut from: impl Read, tail: &Mutex<VecDeque<u8>>) {
    let mut buf = [0u8; 4096];
    loop {
        match from.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => {
                let mut t = tail.lock().unwrap_or_else(|p| p.into_inner());
                t.extend(&buf[..n]);
                let excess = t.len().saturating_sub(STDERR_TAIL_BYTES);
                t.drain(..excess);
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => return,
        }
    }
}
