/** The session page's comments (edit links): what reviewers left, each deletable. */
import { useEffect, useState } from 'react';
import { byTime, deleteComment, listComments, sameComments, type Comment } from '../session/comments';
import { CommentList } from './CommentList';
import { Panel, StatusLine } from './kit/kit';

export function EditorComments({
  token,
  initial,
  t0,
  onSeek,
}: {
  token: string;
  initial: readonly Comment[];
  t0: number;
  onSeek: (tS: number) => void;
}) {
  const [comments, setComments] = useState<Comment[]>(() => byTime(initial));
  const [problem, setProblem] = useState<string | null>(null);
  useEffect(() => {
    let live = true;
    const load = () =>
      listComments(token).then(
        (items) => {
          if (!live) return;
          const next = byTime(items);
          setComments((had) => (sameComments(had, next) ? had : next));
        },
        () => undefined,
      );
    void load();
    const id = window.setInterval(load, 20_000);
    return () => {
      live = false;
      window.clearInterval(id);
    };
  }, [token]);
  return (
    <Panel title={`Comments (${comments.length})`} className="editor-comments">
      <CommentList
        comments={comments}
        t0={t0}
        onSeek={onSeek}
        onDelete={(c) => {
          deleteComment(token, c.id).then(
            () => setComments((list) => list.filter((x) => x.id !== c.id)),
            (e: unknown) =>
              setProblem(
                `The comment was not deleted: ${e instanceof Error ? e.message : String(e)}`,
              ),
          );
        }}
      />
      {problem && <StatusLine tone="problem">{problem}</StatusLine>}
    </Panel>
  );
}
