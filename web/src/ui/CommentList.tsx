/**
 * Timestamped comments as a list: tap one to go to its time; editors can delete (the session
 * page passes onDelete, the review page does not).
 */
import type { Comment } from '../session/comments';
import { Button } from './kit/kit';
import { formatTime as clockText } from './numbers';

export function CommentList({
  comments,
  t0,
  onSeek,
  onDelete,
}: {
  comments: readonly Comment[];
  /** The take's first frame time, s: comments show as times from it. */
  t0: number;
  onSeek: (tS: number) => void;
  onDelete?: (c: Comment) => void;
}) {
  if (comments.length === 0) return <p className="comments__empty muted">No comments yet.</p>;
  return (
    <ol className="comments" aria-label="Comments by time">
      {comments.map((c) => (
        <li key={c.id} className="comments__item" data-comment={c.id}>
          <button
            type="button"
            className="comments__seek"
            onClick={() => onSeek(c.t_s)}
            aria-label={`Go to ${clockText(c.t_s - t0)}: ${c.text}`}
          >
            <span className="comments__time">{clockText(c.t_s - t0)}</span>
            <span className="comments__text">{c.text}</span>
            <span className="comments__author">{c.author ?? 'Anonymous'}</span>
          </button>
          {onDelete && (
            <Button
              variant="quiet"
              aria-label={`Delete the comment at ${clockText(c.t_s - t0)}`}
              onClick={() => onDelete(c)}
            >
              Delete
            </Button>
          )}
        </li>
      ))}
    </ol>
  );
}
