//! Typed indices into a program's tables, so that a module index is never
//! passed where a robot or an action is meant. Each is a `u32` (the
//! compiler checks that every table fits), serialised and displayed as a
//! plain number.

use serde::{Deserialize, Serialize};

macro_rules! id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub u32);

        impl $name {
            /// The id of table entry `i`.
            ///
            /// # Panics
            /// When `i` does not fit in `u32`; the compiler refuses such
            /// programs, so this is a bug, not an input error.
            #[inline]
            pub fn from_index(i: usize) -> Self {
                $name(u32::try_from(i).expect(concat!(stringify!($name), " out of range")))
            }
            /// The table index.
            #[inline]
            pub const fn index(self) -> usize {
                self.0 as usize
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                std::fmt::Display::fmt(&self.0, f)
            }
        }
    };
}

id!(
    /// A module: index into [`Program::modules`](crate::Program::modules).
    ModuleId
);
id!(
    /// A robot: index into [`Program::robots`](crate::Program::robots), also its decision order.
    RobotId
);
id!(
    /// An action: index into [`Program::actions`](crate::Program::actions) and into masks.
    ActionId
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_serialise_as_numbers() {
        assert_eq!(serde_json::to_string(&ModuleId(7)).unwrap(), "7");
        assert_eq!(serde_json::from_str::<RobotId>("3").unwrap(), RobotId(3));
        assert_eq!(serde_json::to_string(&Some(ActionId(2))).unwrap(), "2");
        assert_eq!(ActionId::from_index(5).index(), 5);
    }
}
