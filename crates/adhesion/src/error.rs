//! The library's one error type, composed from the layers' errors with `#[from]` (the
//! shape of diffsol's): the source error is kept (a `toml::de::Error` still says line and
//! column, an `io::Error` keeps its kind so that a closed pipe is recognised), and
//! [`Error::Context`] adds what was being done ("in calibration file x.toml") in front of
//! it, as a chain of [`std::error::Error::source`]s that the binary prints one per line.

use std::fmt::Display;

/// Everything that can go wrong in the toolkit's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Input refused (a file, a row, a field or a parameter outside its accepted range):
    /// the message names it and the accepted range.
    #[error("{0}")]
    Invalid(String),
    /// What was being done, in front of the error that stopped it.
    #[error("{context}")]
    Context {
        /// What was being done.
        context: String,
        /// The error.
        #[source]
        source: Box<Error>,
    },
    /// Reading or writing a file or a stream.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// CSV input or output.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// Parquet input or output (cargo feature `parquet`).
    #[cfg(feature = "parquet")]
    #[error(transparent)]
    Parquet(#[from] parquet::errors::ParquetError),
    /// A TOML file that does not parse or does not fit its schema.
    #[error(transparent)]
    TomlRead(#[from] toml::de::Error),
    /// A value that cannot be written as TOML.
    #[error(transparent)]
    TomlWrite(#[from] toml::ser::Error),
    /// The contact model.
    #[error(transparent)]
    Contact(#[from] contact_model::ContactError),
    /// The vehicle model and simulator.
    #[error(transparent)]
    Vehicle(#[from] vehicle_dynamics::VehicleError),
    /// The creep-force estimator.
    #[error(transparent)]
    Estimator(#[from] estimator::EstimatorError),
    /// Post-processing (wavelets, regressors, spectra).
    #[error(transparent)]
    Postproc(#[from] postproc::PostprocError),
    /// Fusion (indicators, mode tracker, classifier, calibration, evaluation).
    #[error(transparent)]
    Fusion(#[from] fusion::FusionError),
    /// An artefact made for another vehicle than the one in use
    /// ([`crate::vehicle`]).
    #[error(transparent)]
    VehicleMismatch(#[from] crate::vehicle::VehicleMismatch),
}

/// The library's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An input refused, with its message.
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::Invalid(message.into())
    }

    /// This error with `context` in front.
    pub fn context(self, context: impl Display) -> Self {
        Self::Context {
            context: context.to_string(),
            source: Box::new(self),
        }
    }

    /// The errors of the chain, outermost first (this one, then its sources).
    pub fn chain(&self) -> impl Iterator<Item = &(dyn std::error::Error + 'static)> {
        let mut next: Option<&(dyn std::error::Error + 'static)> = Some(self);
        std::iter::from_fn(move || {
            let e = next?;
            next = e.source();
            Some(e)
        })
    }

    /// The first error of type `E` in this chain: behind the contexts, inside the
    /// transparent variants (whose error is not a separate link of
    /// [`std::error::Error::source`]) and down that error's own sources.
    pub fn find<E: std::error::Error + 'static>(&self) -> Option<&E> {
        let mut cur = self;
        let inner: &(dyn std::error::Error + 'static) = loop {
            match cur {
                Self::Context { source, .. } => cur = source,
                Self::Invalid(_) => return None,
                Self::Io(e) => break e,
                Self::Csv(e) => break e,
                #[cfg(feature = "parquet")]
                Self::Parquet(e) => break e,
                Self::TomlRead(e) => break e,
                Self::TomlWrite(e) => break e,
                Self::Contact(e) => break e,
                Self::Vehicle(e) => break e,
                Self::Estimator(e) => break e,
                Self::Postproc(e) => break e,
                Self::Fusion(e) => break e,
                Self::VehicleMismatch(e) => break e,
            }
        };
        let mut next = Some(inner);
        while let Some(e) = next {
            if let Some(t) = e.downcast_ref::<E>() {
                return Some(t);
            }
            next = e.source();
        }
        None
    }

    /// True when the chain ends in a closed pipe (the reader went away): a command-line
    /// front end then ends quietly with success, like other Unix tools.
    pub fn is_broken_pipe(&self) -> bool {
        let pipe = |io: &std::io::Error| io.kind() == std::io::ErrorKind::BrokenPipe;
        self.find::<std::io::Error>().is_some_and(pipe)
            || self
                .find::<csv::Error>()
                .is_some_and(|c| matches!(c.kind(), csv::ErrorKind::Io(io) if pipe(io)))
    }
}

/// True when one link of an error chain (e.g. `anyhow::Error::chain` in a front end) is a
/// closed pipe: an `io::Error` of that kind, a CSV error around one, or this crate's
/// [`Error`] (also boxed, as the source of a context) whose chain ends in one.
pub fn is_broken_pipe_link(e: &(dyn std::error::Error + 'static)) -> bool {
    let pipe = |io: &std::io::Error| io.kind() == std::io::ErrorKind::BrokenPipe;
    e.downcast_ref::<std::io::Error>().is_some_and(pipe)
        || e.downcast_ref::<csv::Error>()
            .is_some_and(|c| matches!(c.kind(), csv::ErrorKind::Io(io) if pipe(io)))
        || e.downcast_ref::<Error>().is_some_and(Error::is_broken_pipe)
        || e.downcast_ref::<Box<Error>>()
            .is_some_and(|b| b.is_broken_pipe())
}

/// `context` / `with_context` on results and options (as `anyhow::Context`), producing
/// [`Error::Context`] around the converted source error.
pub trait ResultExt<T> {
    /// Puts `context` in front of the error.
    fn context(self, context: impl Display) -> Result<T>;
    /// Puts the context `f` computes in front of the error (only on error).
    fn with_context<C: Display>(self, f: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: Into<Error>> ResultExt<T> for std::result::Result<T, E> {
    fn context(self, context: impl Display) -> Result<T> {
        self.map_err(|e| e.into().context(context))
    }
    fn with_context<C: Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

impl<T> ResultExt<T> for Option<T> {
    fn context(self, context: impl Display) -> Result<T> {
        self.ok_or_else(|| Error::invalid(context.to_string()))
    }
    fn with_context<C: Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.ok_or_else(|| Error::invalid(f().to_string()))
    }
}

/// Returns early with [`Error::Invalid`] and a formatted message (as `anyhow::bail!`).
#[macro_export]
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::Error::Invalid(format!($($arg)*)))
    };
}

/// An [`Error::Invalid`] with a formatted message (as `anyhow::anyhow!`).
#[macro_export]
macro_rules! invalid {
    ($($arg:tt)*) => {
        $crate::Error::Invalid(format!($($arg)*))
    };
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The links `anyhow::Error::chain` yields for an error converted from ours.
    fn anyhow_like_chain(e: &Error) -> Vec<&(dyn std::error::Error + 'static)> {
        e.chain().collect()
    }

    #[test]
    fn context_keeps_the_source_and_its_kind() {
        let io = std::io::Error::new(std::io::ErrorKind::BrokenPipe, "pipe closed");
        let e: Error = Err::<(), _>(io).context("cannot write x.csv").unwrap_err();
        assert_eq!(e.to_string(), "cannot write x.csv");
        let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        assert_eq!(chain, ["cannot write x.csv", "pipe closed"]);
        assert!(e.is_broken_pipe());
        let toml_err = toml::from_str::<toml::Table>("x = ").unwrap_err();
        let e = Error::from(toml_err).context("in calibration file c.toml");
        assert!(e.find::<toml::de::Error>().is_some());
        assert!(e.find::<std::io::Error>().is_none());
        assert!(!e.is_broken_pipe());
        // Through anyhow, as the binary sees it.
        let a = anyhow_like_chain(&e);
        assert!(!a.iter().any(|l| is_broken_pipe_link(*l)));
        let io = std::io::Error::new(std::io::ErrorKind::BrokenPipe, "closed");
        let e = Error::from(io).context("a").context("b");
        assert!(
            anyhow_like_chain(&e)
                .iter()
                .any(|l| is_broken_pipe_link(*l))
        );
    }
}
