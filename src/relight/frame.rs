//! The artwork frame: x = image right, y = image up, z = the artwork's normal (toward the
//! viewer), the frame RTI light vectors are written in.

use glam::{DMat3, DVec3};

use crate::scene::model::Artwork;

/// An orthonormal, right-handed frame at the artwork, in world directions: the frame RTI
/// light vectors are written in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArtworkFrame {
    /// World direction of image x.
    pub right: DVec3,
    /// World direction of image y.
    pub up: DVec3,
    /// World direction of the normal (image z).
    pub normal: DVec3,
}

impl ArtworkFrame {
    /// The frame of a scene's artwork.
    pub fn of(artwork: &Artwork) -> Self {
        Self { right: artwork.right, up: artwork.up, normal: artwork.normal }
    }

    /// The frame of an artwork facing `normal` with `up` as near its y axis as the normal
    /// allows (`right = up × normal`); `None` if they are parallel or zero. A bare map's
    /// artwork faces the panorama's centre: `facing(−Z, +Y)`, so its right is −X.
    pub fn facing(normal: DVec3, up: DVec3) -> Option<Self> {
        let normal = normal.try_normalize()?;
        let right = up.cross(normal).try_normalize()?;
        Some(Self { right, up: normal.cross(right), normal })
    }

    /// `artwork_from_world`: rows right, up, normal.
    pub fn artwork_from_world(&self) -> DMat3 {
        DMat3::from_cols(self.right, self.up, self.normal).transpose()
    }

    /// A world direction in the artwork frame (`artwork_from_world · world`).
    pub fn to_artwork(&self, world: DVec3) -> DVec3 {
        DVec3::new(world.dot(self.right), world.dot(self.up), world.dot(self.normal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bare_map_frame_faces_the_panorama_centre() {
        let f = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
        assert_eq!(f.right, DVec3::NEG_X);
        assert_eq!(f.up, DVec3::Y);
        // A light straight at the artwork from the panorama's centre is its normal.
        assert!((f.to_artwork(DVec3::NEG_Z) - DVec3::Z).length() < 1e-15);
        let m = f.artwork_from_world();
        assert!((m * DVec3::NEG_X - DVec3::X).length() < 1e-15);
        assert!(ArtworkFrame::facing(DVec3::Y, DVec3::Y).is_none());
    }
}
