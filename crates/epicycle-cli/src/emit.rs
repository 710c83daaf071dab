//! Standard output: every command prints through [`emit`], so that a closed pipe
//! (`epicycle ... | head`) ends the program quietly.

/// Writes to standard output; a closed pipe (`epicycle ... | head`) ends the program
/// quietly instead of panicking.
pub(crate) fn emit(text: &str) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_all(text.as_bytes()).and_then(|_| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

/// `print!` through [`emit`].
macro_rules! out {
    ($($arg:tt)*) => { $crate::emit::emit(&format!($($arg)*)) };
}

/// `println!` through [`emit`].
macro_rules! outln {
    ($($arg:tt)*) => {{ $crate::emit::emit(&format!($($arg)*)); $crate::emit::emit("\n"); }};
}
