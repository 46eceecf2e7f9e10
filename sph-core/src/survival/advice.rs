//! A complete parameter set for a volume of water. (Skeleton: to be written.)
