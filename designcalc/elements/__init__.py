"""Elements of the models: the multi-stage clutch damper (:mod:`.damper`), prescribed excitation
torques (:mod:`.excitation`) and stage variants of a damper curve (:mod:`.variants`)."""
