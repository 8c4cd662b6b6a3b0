//! Stage one: the scenario as written (after `base` inheritance, overrides
//! and the defaults), typed by serde. Choices are enums; a choice the
//! schema does not know is kept ([`Choice::Unknown`]) so that stage two can
//! report it together with every other problem.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, IntoDeserializer};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
pub use sins_imu::Figure;

mod earth;
mod filter;
mod truth;

pub use self::earth::*;
pub use self::filter::*;
pub use self::truth::*;

/// A choice among the names of `T` (a serde enum of unit variants). A name
/// the schema does not know is kept with serde's message ("unknown variant
/// `x`, expected one of …") for stage two to report.
#[derive(Clone, Debug, PartialEq)]
pub enum Choice<T> {
    /// A known name.
    Known(T),
    /// An unknown one: the text and why it was refused.
    Unknown {
        /// What the file says.
        text: String,
        /// Serde's message.
        message: String,
    },
}

impl<T: Copy> Choice<T> {
    /// The known value, or `Err(message)`.
    pub fn get(&self) -> Result<T, String> {
        match self {
            Self::Known(t) => Ok(*t),
            Self::Unknown { message, .. } => Err(message.clone()),
        }
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Choice<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> de::Visitor<'de> for V<T> {
            type Value = Choice<T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a name (a string)")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                let inner: de::value::StrDeserializer<'_, de::value::Error> = s.into_deserializer();
                Ok(match T::deserialize(inner) {
                    Ok(t) => Choice::Known(t),
                    Err(e) => Choice::Unknown {
                        text: s.to_owned(),
                        message: e.to_string(),
                    },
                })
            }
        }
        d.deserialize_str(V(PhantomData))
    }
}

impl<T: Serialize> Serialize for Choice<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Known(t) => t.serialize(s),
            Self::Unknown { text, .. } => s.serialize_str(text),
        }
    }
}

/// A scenario as written, every default filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Name, used in `summary.json`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Sample interval, s.
    pub dt_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Realisations.
    pub runs: u64,
    /// Scenario seed.
    pub seed: u64,
    /// Worker threads (0: all cores).
    pub threads: u64,
    /// Motion.
    pub trajectory: TrajectorySpec,
    /// Sensor.
    pub sensor: SensorChoice,
    /// Filter.
    pub filter: FilterSpec,
    /// Output.
    pub output: OutputSpec,
    /// The world: flat (paper mode) or WGS-84.
    pub earth: EarthSpec,
    /// The motion on the rotating Earth (`earth.model = "wgs84"`).
    pub motion: MotionSpec,
    /// The IMU's output and installation.
    pub imu: ImuSpec,
    /// GNSS: simulated, or how a log's epochs are used.
    pub gnss: GnssSpec,
    /// Recorded logs to navigate (`sins navigate SCENARIO`).
    pub log: LogSpec,
    /// Starting and running the aided filters on a log.
    pub aided: AidedSpec,
    /// Motion constraints of the aided filters.
    pub constraints: ConstraintSpec,
    /// How large a job may be.
    pub limits: LimitsSpec,
}

/// `[limits]`: the largest job `check` and `run` accept; raise them here,
/// explicitly, for a larger one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Steps per realisation (`duration_s / dt_s`).
    pub max_steps: f64,
    /// Realisations.
    pub max_runs: f64,
    /// Steps × realisations.
    pub max_work: f64,
    /// Rows of a result table: `rms.csv` (steps / `output.decimation` + 1),
    /// and the files of `simulate` (a row per step). They are held in
    /// memory, a few hundred bytes each.
    pub max_rows: f64,
}

/// Output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Every k-th step is written.
    pub decimation: u64,
}

impl ScenarioSpec {
    /// The scenario as TOML that the loader accepts back.
    #[must_use]
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario serialises")
    }
}
