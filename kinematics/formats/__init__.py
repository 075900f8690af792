"""File formats: ASF, AMC and BVH readers and writers, errors, atomic writes."""
