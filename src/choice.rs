//! Closed sets of named choices — relighting methods, samplers, fit models, encodings,
//! decodes — named once, so that files, the command line and the app spell them alike.
//! The library names no command-line crate: the CLI offers [`Choice::ALL`] as the values of
//! its flags.

/// A closed set of named values.
pub trait Choice: Copy + Sized + Send + Sync + 'static {
    /// Every value, in the order they are offered.
    const ALL: &'static [Self];

    /// The value's name in files and on the command line (`moments`, `median-cut`).
    fn label(self) -> &'static str;

    /// One line on what the value means.
    fn about(self) -> &'static str;

    /// The value named `name` (ASCII case ignored).
    fn from_label(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.label().eq_ignore_ascii_case(name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names_are_unique_and_round_trip<T: Choice + PartialEq + std::fmt::Debug>() {
        for (i, a) in T::ALL.iter().enumerate() {
            assert_eq!(T::from_label(a.label()), Some(*a));
            assert!(!a.about().is_empty());
            for b in &T::ALL[i + 1..] {
                assert_ne!(a.label(), b.label());
            }
        }
        assert_eq!(T::from_label("no such value"), None);
    }

    #[test]
    fn every_choice_names_each_value_once() {
        names_are_unique_and_round_trip::<crate::relight::Method>();
        names_are_unique_and_round_trip::<crate::sampling::Method>();
        names_are_unique_and_round_trip::<crate::rti::fit::Model>();
        names_are_unique_and_round_trip::<crate::rti::Encoding>();
        names_are_unique_and_round_trip::<crate::rti::eval::Decode>();
        names_are_unique_and_round_trip::<crate::units::Units>();
        names_are_unique_and_round_trip::<crate::color::adapt::Adaptation>();
    }
}
