//! Finiteness of every floating-point field: a frame carrying NaN or infinity is rejected.

/// True when no floating-point field of the value is NaN or infinite.
pub trait AllFinite {
    /// Whether every `f64` field is finite.
    fn all_finite(&self) -> bool;
}

impl AllFinite for f64 {
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}

impl<const N: usize> AllFinite for [f64; N] {
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl<T: AllFinite> AllFinite for Option<T> {
    fn all_finite(&self) -> bool {
        self.as_ref().is_none_or(AllFinite::all_finite)
    }
}

/// Implements [`AllFinite`] for a struct from the list of its float-carrying fields.
#[macro_export]
macro_rules! all_finite_fields {
    ($ty:ty { $($field:ident),* $(,)? }) => {
        impl $crate::finite::AllFinite for $ty {
            fn all_finite(&self) -> bool {
                true $(&& $crate::finite::AllFinite::all_finite(&self.$field))*
            }
        }
    };
}
