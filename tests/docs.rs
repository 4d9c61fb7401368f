//! Every command the docs show runs: each line of the `sh` code blocks of README.md and
//! docs/*.md that calls `yaks-rs` (or `cargo run --release --`) is run, in file order,
//! against the debug binary, in a scratch folder that holds copies of `worlds/` and
//! `tests/data/` (and `avoid.net`, the hand-made avoider of `tests/khepera_common`, which
//! docs/real-robot.md drives). README.md runs first; then each guide runs in its own copy of
//! the folder README.md left, so a guide may use the runs of the README's tour, as a reader
//! who followed it would. A command must exit 0 within [`TIMEOUT`].
//!
//! So that the whole test takes seconds, commands are shortened, visibly, by [`shorten`]:
//! - `evolve` runs 2 generations of 10, evaluations of 100 steps unless the doc sets
//!   `--steps` (with `--resume`, only a `--generations` changes: it becomes 3), with 3
//!   champions post-evaluated once each (not with `--evaluate-on`, which refuses them);
//! - `analyze` runs episodes of 300 steps unless the doc sets `--steps`;
//! - `--realtime` (100 ms of wall time a step) is dropped;
//! - a command on a robot gets `--period-ms 0` (no waiting for the clock), `drive` without
//!   `--steps` or `--duration` gets `--steps 20`.
//!
//! Robots: a real port (`/dev/ttyS0`, `/dev/ttyUSB0`) becomes a lockstep fake Khepera served
//! by this test (in `worlds/calibration.world` facing its wall for `calibrate`, else in
//! `worlds/avoid-walls.world` at start 1). A line ending in `&` starts a server
//! (`fake-khepera`, `serve`) that lives to the end of its code block; the address it prints
//! on its first line replaces `/dev/pts/N` and `tcp:127.0.0.1:PORT` in the lines after it.
//!
//! Every other line of an `sh` block must be in [`NOT_RUN`], with the reason it is not run.
//! Python snippets (`python` blocks) are not run here:
//! `tests/python/` covers the package and its examples.
#![cfg(feature = "cli")]

mod khepera_common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use khepera_common::{AVOIDER_NET, ChildGuard, output_within, run_config, world};
use yaks::khepera::fake::{self, Clock, FakeServer, ServeOptions};
use yaks::sim::StartChoice;
use yaks::sim::sensor::GeometricIr;

/// The longest a documented command may take, shortened, in the debug build.
const TIMEOUT: Duration = Duration::from_secs(60);

/// Lines of `sh` blocks that are not run, each with why (matched as a prefix).
const NOT_RUN: &[(&str, &str)] = &[
    ("cargo install", "installs into ~/.cargo"),
    ("cargo test", "the test suite this test is part of"),
    ("cargo bench", "benchmarks take minutes"),
    ("cargo build", "the build the tests already made"),
    ("python3 -m venv", "Python set-up: tests/python covers the package"),
    ("pip install", "installs packages"),
    ("python -m yaks.ray_evolve", "needs the Python package and Ray: tests/python/test_ray_evolve.py"),
    ("ray job submit", "needs a Ray cluster and the Python package: tests/python/test_ray_cluster.py"),
    ("python tools/", "needs the Python package"),
    ("python3 tools/", "needs the Python package"),
    ("tools/bench-callgrind.sh", "needs valgrind and a release build"),
    ("tools/bench-evolve.sh", "a benchmark: whole evolution runs, minutes"),
    (
        "yaks-rs world convert chaos.world",
        "needs a KSim 2.0 world, not shipped (tests/ksim_import.rs converts them all)",
    ),
    ("yaks-rs sim worlds/avoid-walls.world --ir sampled", "needs the Evorobot tables, not shipped (tests/sensors.rs)"),
];

/// One runnable line of a doc.
#[derive(Debug, Clone, PartialEq)]
struct DocCommand {
    /// `FILE:LINE` of its first line.
    place: String,
    /// The command as written, continuation lines joined, comment and `&` dropped.
    text: String,
    /// Ends in `&`: a server that runs to the end of its block.
    background: bool,
    /// Index of its code block within the file.
    block: usize,
}

/// The lines of a doc's `sh` code blocks, continuations joined and comments stripped.
fn sh_lines(file: &str, text: &str) -> Vec<DocCommand> {
    let mut out = Vec::new();
    let mut in_sh = None::<bool>;
    let mut block = 0;
    let mut pending = String::new();
    let mut first_line = 0;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if let Some(fence) = trimmed.strip_prefix("```") {
            in_sh = match in_sh {
                None => Some(matches!(fence.trim(), "sh" | "bash" | "shell")),
                Some(_) => {
                    block += 1;
                    None
                }
            };
            continue;
        }
        if in_sh != Some(true) {
            continue;
        }
        let code = match trimmed.find(" #") {
            Some(at) => &trimmed[..at],
            None if trimmed.starts_with('#') => "",
            None => trimmed,
        };
        if pending.is_empty() {
            first_line = i + 1;
        }
        if let Some(head) = code.strip_suffix('\\') {
            pending.push_str(head.trim());
            pending.push(' ');
            continue;
        }
        pending.push_str(code.trim());
        let joined = std::mem::take(&mut pending);
        let joined = joined.trim();
        if joined.is_empty() {
            continue;
        }
        let (joined, background) = match joined.strip_suffix('&') {
            Some(head) if !head.ends_with('&') => (head.trim(), true),
            _ => (joined, false),
        };
        let joined = match joined.strip_prefix("cargo run --release -- ") {
            Some(rest) => format!("yaks-rs {rest}"),
            None => joined.to_string(),
        };
        out.push(DocCommand { place: format!("{file}:{first_line}"), text: joined, background, block });
    }
    out
}

/// Set `flag`'s value (the token after it), or append both.
fn set(tokens: &mut Vec<String>, flag: &str, value: &str) {
    match tokens.iter().position(|t| t == flag) {
        Some(at) if at + 1 < tokens.len() => tokens[at + 1] = value.to_string(),
        _ => tokens.extend([flag.to_string(), value.to_string()]),
    }
}

fn has(tokens: &[String], flag: &str) -> bool {
    tokens.iter().any(|t| t == flag || t.starts_with(&format!("{flag}=")))
}

/// The command as this test runs it: shorter, as the module doc says.
fn shorten(text: &str) -> String {
    let mut tokens: Vec<String> = text.split_whitespace().map(str::to_string).filter(|t| t != "--realtime").collect();
    let subcommand = tokens.get(1).cloned().unwrap_or_default();
    let on_robot = ["--port", "--robot-port", "--evaluate-on"].iter().any(|f| has(&tokens, f));
    if subcommand == "evolve" {
        if has(&tokens, "--resume") {
            if has(&tokens, "--generations") {
                set(&mut tokens, "--generations", "3");
            }
        } else {
            set(&mut tokens, "--generations", "2");
            set(&mut tokens, "--population", "10");
            if !has(&tokens, "--steps") {
                set(&mut tokens, "--steps", "100");
            }
            if !has(&tokens, "--evaluate-on") {
                if !has(&tokens, "--champions") {
                    set(&mut tokens, "--champions", "3");
                }
                set(&mut tokens, "--champion-trials", "1");
            }
        }
    }
    if subcommand == "analyze" && !has(&tokens, "--steps") {
        set(&mut tokens, "--steps", "300");
    }
    if on_robot && !has(&tokens, "--period-ms") {
        set(&mut tokens, "--period-ms", "0");
    }
    if subcommand == "drive" && !has(&tokens, "--steps") && !has(&tokens, "--duration") {
        set(&mut tokens, "--steps", "20");
    }
    tokens.join(" ")
}

/// A lockstep fake Khepera served by the test, for a command written for a real port.
fn test_fake(command: &str) -> FakeServer {
    let (name, start) =
        if command.starts_with("yaks-rs calibrate") { ("calibration.world", 0) } else { ("avoid-walls.world", 1) };
    let brain = fake::simulated(
        world(name),
        Box::new(GeometricIr::default()),
        run_config(),
        StartChoice::Index(start),
        1,
        Clock::Lockstep,
    )
    .expect("start");
    FakeServer::start(brain, ServeOptions::default()).expect("pty")
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for entry in std::fs::read_dir(from).expect("read_dir") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("file type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy");
        }
    }
}

/// The scratch folder the commands run in, and a folder whose `yaks-rs` is the debug binary.
fn scratch() -> (PathBuf, PathBuf) {
    let root = std::env::temp_dir().join(format!("yaks-docs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (work, bin) = (root.join("work"), root.join("bin"));
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    copy_dir(&repo.join("worlds"), &work.join("worlds"));
    copy_dir(&repo.join("tests/data"), &work.join("tests/data"));
    std::fs::write(work.join("avoid.net"), AVOIDER_NET).expect("avoid.net");
    std::fs::create_dir_all(&bin).expect("bin");
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_yaks-rs"), bin.join("yaks-rs")).expect("symlink");
    (work, bin)
}

fn shell(command: &str, work: &Path, bin: &Path) -> Command {
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let mut cmd = Command::new("sh");
    cmd.arg("-c").arg(format!("exec {command}")).current_dir(work).env("PATH", path);
    cmd
}

/// Start a background server and read the address on its first line (`None`: it printed none).
fn start_server(command: &str, work: &Path, bin: &Path) -> (ChildGuard, Option<String>) {
    use std::io::BufRead;
    let mut cmd = shell(command, work, bin);
    let mut child = ChildGuard(
        cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::null()).spawn().expect("spawn"),
    );
    let stdout = child.0.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = std::io::BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx.recv_timeout(Duration::from_secs(10)).unwrap_or_default();
    let line = line.trim().to_string();
    (child, (!line.is_empty()).then_some(line))
}

/// The doc files, README.md first.
fn doc_files() -> Vec<PathBuf> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut docs: Vec<PathBuf> = std::fs::read_dir(repo.join("docs"))
        .expect("docs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    docs.insert(0, repo.join("README.md"));
    docs
}

/// Run the commands of one doc in `work`: how many ran, and what failed.
fn run_doc(name: &str, text: &str, work: &Path, bin: &Path) -> (usize, Vec<String>) {
    let mut failures = Vec::new();
    let mut ran = 0;
    let mut servers: Vec<ChildGuard> = Vec::new();
    let mut address: Option<String> = None;
    let mut block = usize::MAX;
    for line in sh_lines(name, text) {
        if line.block != block {
            (block, address) = (line.block, None);
            servers.clear();
        }
        if NOT_RUN.iter().any(|(prefix, _)| line.text.starts_with(prefix)) {
            continue;
        }
        if !line.text.starts_with("yaks-rs ") {
            failures.push(format!("{}: `{}` is neither a yaks-rs command nor in NOT_RUN", line.place, line.text));
            continue;
        }
        let mut run = shorten(&line.text);
        let mut robot = None;
        let placeholders = ["/dev/pts/N", "tcp:127.0.0.1:PORT"];
        match (&address, placeholders.iter().find(|p| run.contains(*p))) {
            (Some(at), _) => placeholders.iter().for_each(|p| run = run.replace(p, at)),
            (None, Some(placeholder)) => {
                failures.push(format!(
                    "{}: `{}` uses {placeholder}, but no server of its block printed an address",
                    line.place, line.text
                ));
                continue;
            }
            (None, None) => {}
        }
        for port in ["/dev/ttyS0", "/dev/ttyUSB0"] {
            if run.contains(port) {
                let fake = robot.insert(test_fake(&run));
                run = run.replace(port, fake.pty_path());
            }
        }
        ran += 1;
        if line.background {
            let (child, first) = start_server(&run, work, bin);
            match first {
                Some(first) => address = Some(first),
                None => failures.push(format!("{}: `{}` printed no address\n  ran: {run}", line.place, line.text)),
            }
            servers.push(child);
            continue;
        }
        let out = output_within(shell(&run, work, bin), TIMEOUT);
        if !out.status.success() {
            let stderr = String::from_utf8_lossy(&out.stderr);
            let tail: Vec<&str> = stderr.lines().rev().take(6).collect();
            let tail: Vec<&str> = tail.into_iter().rev().collect();
            failures.push(format!(
                "{}: `{}` failed ({})\n  ran: {run}\n  {}",
                line.place,
                line.text,
                out.status,
                tail.join("\n  ")
            ));
        }
    }
    (ran, failures)
}

/// README.md runs first, in the scratch folder; then each guide, in a copy of the folder as
/// README.md left it (the runs of its tour), all guides at once.
#[test]
fn every_documented_command_runs() {
    let (work, bin) = scratch();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let docs = doc_files();
    let read = |file: &PathBuf| {
        let name = file.strip_prefix(repo).expect("in the repository").display().to_string();
        let text = std::fs::read_to_string(file).expect("doc");
        (name, text)
    };
    let (readme, readme_text) = read(&docs[0]);
    let (mut ran, mut failures) = run_doc(&readme, &readme_text, &work, &bin);
    let results: Vec<(usize, Vec<String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = docs[1..]
            .iter()
            .map(|file| {
                let (name, text) = read(file);
                let own = work.with_file_name(name.replace('/', "-"));
                copy_dir(&work, &own);
                let bin = &bin;
                scope.spawn(move || run_doc(&name, &text, &own, bin))
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("doc thread")).collect()
    });
    for (n, f) in results {
        ran += n;
        failures.extend(f);
    }
    assert!(ran > 20, "only {ran} documented commands found");
    assert!(failures.is_empty(), "{} documented command(s) do not run:\n{}", failures.len(), failures.join("\n"));
    let _ = std::fs::remove_dir_all(work.parent().expect("root"));
}

#[test]
fn code_blocks_are_read_as_written() {
    let doc = "text\n```sh\nyaks-rs a b   # comment\n# only a comment\ncargo run --release -- c \\\n    d\nyaks-rs serve x &   # prints\n```\n```text\nyaks-rs not-sh\n```\n```sh\nyaks-rs e\n```\n";
    let lines = sh_lines("f.md", doc);
    let texts: Vec<(&str, bool, usize)> = lines.iter().map(|l| (l.text.as_str(), l.background, l.block)).collect();
    assert_eq!(
        texts,
        [("yaks-rs a b", false, 0), ("yaks-rs c d", false, 0), ("yaks-rs serve x", true, 0), ("yaks-rs e", false, 2)]
    );
    assert_eq!(lines[1].place, "f.md:5");
}

#[test]
fn long_commands_are_shortened_visibly() {
    assert_eq!(
        shorten("yaks-rs evolve worlds/maze.world --population 150"),
        "yaks-rs evolve worlds/maze.world --population 10 --generations 2 --steps 100 --champions 3 --champion-trials 1"
    );
    assert_eq!(
        shorten("yaks-rs evolve --resume runs/x --generations 200"),
        "yaks-rs evolve --resume runs/x --generations 3"
    );
    assert_eq!(shorten("yaks-rs drive --port P n.net"), "yaks-rs drive --port P n.net --period-ms 0 --steps 20");
    assert_eq!(shorten("yaks-rs sim w --realtime --view"), "yaks-rs sim w --view");
    assert_eq!(shorten("yaks-rs analyze w n.net --steps 50"), "yaks-rs analyze w n.net --steps 50");
}
