//! Protocol version, schema fingerprint and the handshake check.

use postcard_schema::key::hash::fnv1a64::hash_ty_path;

use crate::messages::{
    Envelope, FIRMWARE_NAME_LEN, FIRMWARE_VERSION_LEN, HelloReply, HostToMcu, LOG_TEXT_LEN,
    McuToHost, POINTS_PER_CHUNK,
};

/// Protocol version. Bump it on any change of meaning that the schema cannot
/// see (units, semantics); a change of types already changes
/// [`SCHEMA_FINGERPRINT`].
pub const PROTOCOL_VERSION: u16 = 1;

/// The salt hashed before the schema: the protocol name and the capacities
/// of the bounded collections, which postcard-schema does not record (a
/// different capacity must give a different fingerprint, since the receiver
/// would reject longer sequences). The assertions below force an update of
/// this string when a capacity changes.
pub const FINGERPRINT_SALT: &str =
    "ankle-hil/protocol;points_per_chunk=16;firmware_name=24;firmware_version=16;log_text=64";

const _: () = {
    assert!(POINTS_PER_CHUNK == 16);
    assert!(FIRMWARE_NAME_LEN == 24);
    assert!(FIRMWARE_VERSION_LEN == 16);
    assert!(LOG_TEXT_LEN == 64);
};

/// Fingerprint of the message schema: 64-bit FNV-1a (postcard-schema's
/// `hash_ty_path`) over [`FINGERPRINT_SALT`] and the postcard schema of
/// `(Envelope<HostToMcu>, Envelope<McuToHost>)` — every field name, variant
/// name and primitive type, in wire order. Computed at compile time.
pub const SCHEMA_FINGERPRINT: u64 = u64::from_le_bytes(hash_ty_path::<(
    Envelope<HostToMcu>,
    Envelope<McuToHost>,
)>(FINGERPRINT_SALT));

/// The two ends run different protocol definitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "protocol mismatch: ours is version {local_version} fingerprint {local_fingerprint:#018x}, \
     theirs is version {remote_version} fingerprint {remote_fingerprint:#018x}"
)]
pub struct HandshakeError {
    /// Our protocol version.
    pub local_version: u16,
    /// Our schema fingerprint.
    pub local_fingerprint: u64,
    /// The peer's protocol version.
    pub remote_version: u16,
    /// The peer's schema fingerprint.
    pub remote_fingerprint: u64,
}

impl HandshakeError {
    /// Whether the versions differ (otherwise only the fingerprints do).
    pub fn version_differs(&self) -> bool {
        self.local_version != self.remote_version
    }
}

/// Accept the peer only if both its version and its fingerprint equal ours
/// ([`PROTOCOL_VERSION`], [`SCHEMA_FINGERPRINT`]).
pub fn check_handshake(remote_version: u16, remote_fingerprint: u64) -> Result<(), HandshakeError> {
    check_handshake_with(
        PROTOCOL_VERSION,
        SCHEMA_FINGERPRINT,
        remote_version,
        remote_fingerprint,
    )
}

/// [`check_handshake`] with explicit local values (for tests and tools).
pub fn check_handshake_with(
    local_version: u16,
    local_fingerprint: u64,
    remote_version: u16,
    remote_fingerprint: u64,
) -> Result<(), HandshakeError> {
    if local_version == remote_version && local_fingerprint == remote_fingerprint {
        Ok(())
    } else {
        Err(HandshakeError {
            local_version,
            local_fingerprint,
            remote_version,
            remote_fingerprint,
        })
    }
}

/// Host side: check the MCU's [`HelloReply`].
pub fn check_hello_reply(reply: &HelloReply) -> Result<(), HandshakeError> {
    check_handshake(reply.protocol_version, reply.schema_fingerprint)
}

impl HostToMcu {
    /// The `Hello` this build of the protocol sends.
    pub const fn hello() -> Self {
        HostToMcu::Hello {
            protocol_version: PROTOCOL_VERSION,
            schema_fingerprint: SCHEMA_FINGERPRINT,
        }
    }
}
