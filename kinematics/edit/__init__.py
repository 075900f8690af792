"""Operations on whole motions: displacement keys, contacts, foot locking, history, sidecars."""
