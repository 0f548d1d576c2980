//! Signal blocks against exact values.
