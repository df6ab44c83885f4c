"""The deep convolutional classifier of Fig. 5.4 for the seven wrist movements, in torch.

Input: one T5.2 feature pair, 16 values (8 channels of the current window and 8 of the previous
one, or WL and MAV of the same window), standardised with the training set's mean and standard
deviation. A 2-D convolution with 3 filters of 3×1 (stride 1, no padding) over the 16×1 input
gives 3 × 14 values; ReLU; flattened to 42; a fully connected layer to the 7 classes; softmax
(folded into the cross-entropy while training). Trainable: 3·3 + 3 = 12 in the convolution and
7·42 + 7 = 301 in the fully connected layer, 313 in all (§5.3.2).

Training: full-batch Adam on the cross-entropy of the training windows, keeping the parameters
of the best validation accuracy (ties: lower validation loss), seeded; single precision. (The
thesis ran 100,000 iterations; on these sets the validation accuracy settles within 1,000.)
"""

from dataclasses import dataclass

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

__all__ = ["CnnTraining", "WristCnn", "train_cnn"]

INPUTS, CLASSES, FILTERS = 16, 7, 3


class WristCnn(nn.Module):
    """Fig. 5.4: conv 3 × (3×1) → ReLU → flatten (42) → linear (7); the input standardisation
    (``mean``, ``std``) is kept as buffers, not trained."""

    def __init__(self) -> None:
        super().__init__()
        self.conv = nn.Conv2d(1, FILTERS, kernel_size=(3, 1))
        self.fc = nn.Linear(FILTERS * (INPUTS - 2), CLASSES)
        self.register_buffer("mean", torch.zeros(INPUTS))
        self.register_buffer("std", torch.ones(INPUTS))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Class scores (logits) of a batch of feature pairs (B, 16). The 3×1 convolution is
        computed as a product of each run of 3 inputs with the filters (the same numbers as
        ``self.conv`` of the (B, 1, 16, 1) input, flattened filter by filter, many times faster
        on a large batch)."""
        z = ((x - self.mean) / self.std).reshape(-1, INPUTS)
        runs = z.unfold(1, 3, 1)  # (B, 14, 3)
        conv = runs @ self.conv.weight[:, 0, :, 0].T + self.conv.bias  # (B, 14, filters)
        return self.fc(torch.relu(conv).transpose(1, 2).flatten(1))

    def predict(self, x: NDArray) -> NDArray[np.int64]:
        """The class of each feature pair (B, 16)."""
        with torch.no_grad():
            return self(torch.as_tensor(x, dtype=torch.float32)).argmax(1).numpy()

    def parameters_count(self) -> int:
        return sum(p.numel() for p in self.parameters() if p.requires_grad)


@dataclass(frozen=True)
class CnnTraining:
    """How training went: iterations run, the best validation accuracy and its iteration."""

    iterations: int
    best_iteration: int
    val_accuracy: float


def train_cnn(
    x_train: NDArray,
    y_train: NDArray,
    x_val: NDArray,
    y_val: NDArray,
    seed: int,
    iterations: int = 1000,
    rate: float = 1e-2,
) -> tuple[WristCnn, CnnTraining]:
    """Train :class:`WristCnn` (module docstring) on one thread; returns the best-validation
    model."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # a 313-parameter model: threads only add overhead
    try:
        return _train(x_train, y_train, x_val, y_val, seed, iterations, rate)
    finally:
        torch.set_num_threads(threads)


def _train(x_train, y_train, x_val, y_val, seed, iterations, rate):
    torch.manual_seed(seed)
    model = WristCnn()
    mean = x_train.mean(0)
    std = x_train.std(0)
    model.mean.copy_(torch.as_tensor(mean, dtype=torch.float32))
    model.std.copy_(torch.as_tensor(np.where(std > 0, std, 1.0), dtype=torch.float32))
    xt = torch.as_tensor(x_train, dtype=torch.float32)
    yt = torch.as_tensor(np.asarray(y_train, np.int64))
    xv = torch.as_tensor(x_val, dtype=torch.float32)
    yv = torch.as_tensor(np.asarray(y_val, np.int64))
    optimiser = torch.optim.Adam(model.parameters(), lr=rate)
    loss_of = nn.CrossEntropyLoss()
    best, best_state, best_iteration = (-1.0, -np.inf), None, 0
    for iteration in range(iterations):
        optimiser.zero_grad()
        loss_of(model(xt), yt).backward()
        optimiser.step()
        if iteration % 10 == 9 or iteration == iterations - 1:
            with torch.no_grad():
                scores = model(xv)
                accuracy = float((scores.argmax(1) == yv).double().mean())
                key = (accuracy, -float(loss_of(scores, yv)))  # accuracy, then lower loss
            if key > best:
                best, best_iteration = key, iteration + 1
                best_state = {k: v.clone() for k, v in model.state_dict().items()}
    model.load_state_dict(best_state)
    return model, CnnTraining(iterations, best_iteration, best[0])
