//! Which instruction set the stereo row kernels run with, detected once per call, and the
//! [`dispatch!`] that calls a kernel's portable or AVX2 copy.
//!
//! The census and SGM kernels are written once (`#[inline(always)]`) and compiled twice: portable
//! (SSE2 on x86-64) and, inside each module's `avx2` wrappers, with AVX2 and POPCNT enabled, which
//! doubles the vector width of the path recursion and makes the census popcount one instruction.
//! The wrappers may only run behind a [`Token`], which exists only when the CPU has both features.
//! Both copies give the same integers (property tests compare them).

/// The kernels to run.
#[derive(Clone, Copy)]
pub(super) enum Isa {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2(Token),
}

impl Isa {
    pub(super) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = Token::detect() {
            return Self::Avx2(token);
        }
        Self::Portable
    }
}

/// Proof that the CPU has AVX2 and POPCNT.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(super) struct Token(());

#[cfg(target_arch = "x86_64")]
impl Token {
    fn detect() -> Option<Self> {
        (std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt")).then_some(Self(()))
    }
}

/// `dispatch!(isa, kernel(args))`: the calling module's `avx2::kernel` under an AVX2 token, its
/// portable `kernel` otherwise.
macro_rules! dispatch {
    ($isa:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $isa {
            #[cfg(target_arch = "x86_64")]
            $crate::stereo::simd::Isa::Avx2(_) => {
                // SAFETY: a `simd::Token` exists only once the CPU has reported AVX2 and POPCNT.
                unsafe { avx2::$f($($arg),*) }
            }
            $crate::stereo::simd::Isa::Portable => $f($($arg),*),
        }
    };
}
pub(super) use dispatch;
