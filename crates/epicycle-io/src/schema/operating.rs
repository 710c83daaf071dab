//! The `[operating]` section: the speed and its range.

use epicycle_core::operating::Speed;
use toml::{Table, Value};

use super::reader::*;
use crate::units::Kind;

impl Reader {
    pub(super) fn speed(&mut self, root: &Table) -> Option<Option<Speed>> {
        let Some(t) = self.table(root, "", "operating", false) else {
            return Some(None);
        };
        self.keys("operating", t, &["speed", "speed_range"]);
        match (t.get("speed"), t.get("speed_range")) {
            (Some(_), Some(v)) => {
                self.err(
                    "operating.speed_range",
                    show(v),
                    "give either speed or speed_range, not both",
                );
                None
            }
            (Some(_), None) => self
                .quantity("operating", t, "speed", Kind::Speed, Sign::Positive, true)
                .map(|sun| Some(Speed::Constant { sun })),
            (None, Some(Value::Array(items))) if items.len() == 2 => {
                let lo = self.value(
                    "operating.speed_range[0]",
                    &items[0],
                    Kind::Speed,
                    Sign::NonNegative,
                );
                let hi = self.value(
                    "operating.speed_range[1]",
                    &items[1],
                    Kind::Speed,
                    Sign::Positive,
                );
                let (min, max) = (lo?, hi?);
                if max <= min {
                    self.err(
                        "operating.speed_range",
                        show(&t["speed_range"]),
                        "must be [low, high] with low < high",
                    );
                    return None;
                }
                Some(Some(Speed::Range { min, max }))
            }
            (None, Some(v)) => {
                self.err(
                    "operating.speed_range",
                    show(v),
                    "must be [low, high], e.g. [\"500 rpm\", \"3000 rpm\"]",
                );
                None
            }
            (None, None) => Some(None),
        }
    }
}
