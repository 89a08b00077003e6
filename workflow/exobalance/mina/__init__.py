"""Mina v2 (paper 000, Mummolo et al. 2018): the combined human-exoskeleton model, its planar chain
and Pinocchio reference, the Linear Linkage Actuator, the contact-specific COM workspaces and the
reference gait."""
