"""File formats: ASF, AMC, BVH and glTF readers and writers, errors, atomic writes."""
