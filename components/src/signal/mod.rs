//! Signal blocks (S-type).
