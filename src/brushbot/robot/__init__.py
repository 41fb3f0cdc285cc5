"""robot layer."""
